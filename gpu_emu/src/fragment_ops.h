// The per-sample fragment operations after coverage — depth bounds on the stored depth, two-sided
// stencil, depth — as one set of routines that every tile rasterizer path (general and SIMD)
// calls, so there is one definition of what a sample's tests do. Private to gpu_emu/src.
#pragma once

#include <cstdint>

#include "cmdbuf/method.h"
#include "raster_internal.h"

namespace cf::gpu::raster {

[[gnu::always_inline]] inline bool compareFunc(uint32_t func, uint32_t a, uint32_t b) {  // a OP b
    namespace g = cmdbuf::gcm;
    switch (func) {
        case g::CompareFunc::NEVER: return false;
        case g::CompareFunc::LESS: return a < b;
        case g::CompareFunc::EQUAL: return a == b;
        case g::CompareFunc::LEQUAL: return a <= b;
        case g::CompareFunc::GREATER: return a > b;
        case g::CompareFunc::NOTEQUAL: return a != b;
        case g::CompareFunc::GEQUAL: return a >= b;
        default: return true;  // ALWAYS
    }
}

[[gnu::always_inline]] inline uint32_t stencilOp(uint32_t op, uint32_t s, uint32_t ref) {
    namespace g = cmdbuf::gcm;
    switch (op) {
        case g::StencilOp::ZERO: return 0;
        case g::StencilOp::REPLACE: return ref;
        case g::StencilOp::INCR: return s < 0xFF ? s + 1 : 0xFF;
        case g::StencilOp::DECR: return s > 0 ? s - 1 : 0;
        case g::StencilOp::INVERT: return ~s & 0xFF;
        case g::StencilOp::INCR_WRAP: return (s + 1) & 0xFF;
        case g::StencilOp::DECR_WRAP: return (s - 1) & 0xFF;
        default: return s;  // KEEP
    }
}

// The stencil value after `op` on `s` through the face's write mask.
[[gnu::always_inline]] inline uint32_t stencilAfter(const StencilFace& f, uint32_t op, uint32_t s) {
    return (s & ~f.writeMask) | (stencilOp(op, s, f.ref) & f.writeMask);
}

// The face whose stencil state a triangle uses.
inline const StencilFace& stencilFace(const DrawState& s, bool front) { return (!front && s.twoSidedStencil) ? s.back : s.front; }

// Depth bounds: the test reads the depth already stored at the sample (EXT_depth_bounds_test),
// not the fragment's.
[[gnu::always_inline]] inline bool depthBoundsPass(const RasterContext& rc, uint32_t storedZs) {
    const uint32_t stored = storedZs >> 8;
    return stored >= rc.dbMin && stored <= rc.dbMax;
}

// Stencil and depth for one sample; returns true when the sample passes both. Applies the
// stencil ops and the depth write, and counts the rejections.
[[gnu::always_inline]] inline bool depthStencil(const RasterContext& rc, uint32_t* zs, uint32_t depth, bool front, DrawStats& st) {
    const DrawState& s = *rc.s;
    const uint32_t stored = *zs;
    uint32_t stencil = stored & 0xFF;
    const uint32_t storedDepth = stored >> 8;
    const StencilFace& f = stencilFace(s, front);
    if (s.stencilTest && !compareFunc(f.func, f.ref & f.funcMask, stencil & f.funcMask)) {
        stencil = stencilAfter(f, f.opFail, stencil);
        *zs = (stored & ~0xFFu) | stencil;
        ++st.rejectedStencil;
        return false;
    }
    if (s.depthTest && !compareFunc(s.depthFunc, depth, storedDepth)) {
        if (s.stencilTest) {
            stencil = stencilAfter(f, f.opZfail, stencil);
            *zs = (stored & ~0xFFu) | stencil;
        }
        ++st.rejectedDepth;
        return false;
    }
    if (s.stencilTest) stencil = stencilAfter(f, f.opZpass, stencil);
    uint32_t newDepth = storedDepth;
    if (s.depthTest && s.depthWrite) {
        newDepth = depth;
        ++st.depthWrites;
    }
    *zs = (newDepth << 8) | stencil;
    return true;
}

}  // namespace cf::gpu::raster
