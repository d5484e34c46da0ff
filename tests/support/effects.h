// The forward pass's and the post chain's optional effects all switched off. A test of one effect
// (its golden image, what switching it off changes) starts from this and turns on only its own,
// so the image shows that effect alone and another effect's change never moves it.
#pragma once

#include "renderer/frame.h"

namespace cf::render::testing {

inline RenderOptions withoutEffects(RenderOptions o) {
    o.transparent = false;
    o.autoExposure = false;  // the fixed --exposure
    o.grading = false;
    o.vignette = false;
    return o;
}

}  // namespace cf::render::testing
