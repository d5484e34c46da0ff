// The forward pass's and the post chain's optional effects switched off. A test of one effect
// (its golden image, what switching it off changes) starts from withoutEffects() and turns on
// only its own, so the image shows that effect alone and another effect's change never moves it.
#pragma once

#include "renderer/frame.h"

namespace cf::render::testing {

// The post chain's optional passes off (the resolve and the tone map stay): they never touch the
// G-buffer or RT0.
inline RenderOptions withoutPost(RenderOptions o) {
    o.motionBlur = false;
    o.dof = false;
    o.bloom = false;
    o.autoExposure = false;  // the fixed --exposure
    o.grading = false;
    o.vignette = false;
    o.grain = false;
    return o;
}

// The forward pass off: nothing is blended into RT0 after the lights and the sun.
inline RenderOptions withoutForward(RenderOptions o) {
    o.transparent = false;
    o.particles = false;
    o.coronas = false;
    return o;
}

inline RenderOptions withoutEffects(RenderOptions o) { return withoutPost(withoutForward(o)); }

}  // namespace cf::render::testing
