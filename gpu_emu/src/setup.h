// Triangle setup (llvmpipe's lp_setup): clipping against the near plane and the guard band,
// the perspective divide and viewport, 24.8 fixed-point edge functions with the top-left fill
// rule, culling, and the depth, 1/w and varying planes a tile rasterizes. Private to gpu_emu/src.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "draw_state.h"
#include "raster_internal.h"
#include "rasterizer.h"

namespace cf::gpu::raster {

constexpr float kGuardBand = 8192.0f;  // pixels beyond the viewport before clipping against it

struct SetupContext {
    const DrawState* s;
    uint32_t varyings;
    int32_t clipMinX, clipMinY, clipMaxX, clipMaxY;  // inclusive pixel bounds: surface clip ∩ scissor
    float gbx, gby;                                   // guard band in clip space (× w)
    std::vector<Triangle>* out;
    std::vector<VaryingPlanes>* planes;
    DrawStats* stats;
};

// What setup needs of a vertex after the perspective divide and the viewport: window x, y, z,
// 1/w, the window position in fixed point and the varyings divided by w. A function of the
// vertex alone, so an unclipped triangle reads it from the transformed vertex (computed once per
// vertex); a clipped polygon's vertices are projected when they are made.
struct WindowVertex {
    float wx, wy, wz, iw;
    int64_t X, Y;
    const float (*varW)[4];  // varyings / w
};

// Projects clip-space `pos` and writes `varyings` varyings / w to varW.
inline void project(const DrawState& s, const float* pos, const float (*var)[4], uint32_t varyings, WindowVertex& out,
                    float (*varW)[4]) {
    out.iw = 1.0f / pos[3];
    out.wx = pos[0] * out.iw * s.viewportScale[0] + s.viewportOffset[0];
    out.wy = pos[1] * out.iw * s.viewportScale[1] + s.viewportOffset[1];
    out.wz = pos[2] * out.iw * s.viewportScale[2] + s.viewportOffset[2];
    out.X = std::llrint(static_cast<double>(out.wx) * kOne);  // round to nearest (even): cvtsd2si
    out.Y = std::llrint(static_cast<double>(out.wy) * kOne);
    for (uint32_t k = 0; k < varyings; ++k)
        for (int c = 0; c < 4; ++c) varW[k][c] = var[k][c] * out.iw;
    out.varW = varW;
}

// The transformed vertices of a draw, one record of `floats` floats each (TransformedVertex).
struct TransformedLayout {
    uint32_t count;  // varyings
    size_t floats;
    static TransformedLayout of(uint32_t varyings) { return {varyings, 12 + 8 * size_t{varyings}}; }
    // position (clip space) | wx wy wz 1/w | X, Y (int64) | varyings | varyings / w
    static const float* position(const float* v) { return v; }
    const float (*varyings(const float* v) const)[4] { return reinterpret_cast<const float(*)[4]>(v + 12); }
    float (*varyingsW(float* v) const)[4] { return reinterpret_cast<float(*)[4]>(v + 12 + 4 * count); }
    WindowVertex window(const float* v) const {
        WindowVertex w;
        w.wx = v[4], w.wy = v[5], w.wz = v[6], w.iw = v[7];
        std::memcpy(&w.X, v + 8, 8);
        std::memcpy(&w.Y, v + 10, 8);
        w.varW = reinterpret_cast<const float(*)[4]>(v + 12 + 4 * count);
        return w;
    }
    // Fills everything after the position and varyings the program wrote.
    void complete(const DrawState& s, float* v) const {
        WindowVertex w;
        project(s, v, varyings(v), count, w, varyingsW(v));
        v[4] = w.wx, v[5] = w.wy, v[6] = w.wz, v[7] = w.iw;
        std::memcpy(v + 8, &w.X, 8);
        std::memcpy(v + 10, &w.Y, 8);
    }
};

// Clip (near plane and guard band), project and set up one transformed triangle (v[i]: a
// TransformedLayout record), appending what survives to ctx.out / ctx.planes.
void processTriangle(SetupContext& ctx, const TransformedLayout& layout, const float* const v[3]);

}  // namespace cf::gpu::raster
