// The built-in level at reduced detail, baked with small maps, and the small frame the renderer's
// proofs render it at (the light and sun tests).
#pragma once

#include "renderer/bake.h"
#include "renderer/frame.h"
#include "renderer/street.h"

namespace cf::render::testing {

inline const Scene& reducedStreet() {
    static const Scene s = [] {
        StreetOptions so;
        so.detail = 0.25f;
        so.textureSize = 128;
        Scene sc = buildStreet(so);
        BakeOptions bo;
        bo.sunMapSize = 512;
        bo.skyMapSize = 128;
        bo.skyDirections = 16;
        bake(sc, bo);
        return sc;
    }();
    return s;
}

// 160 × 96, 2× MSAA, 3 SPUs, 2 raster threads.
inline RenderOptions smallFrame() {
    RenderOptions o;
    o.width = 160;
    o.height = 96;
    o.msaa = 2;
    o.spus = 3;
    o.rasterThreads = 2;
    return o;
}

}  // namespace cf::render::testing
