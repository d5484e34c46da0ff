#include "texture.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "cmdbuf/args.h"
#include "cmdbuf/method.h"
#include "common/check.h"
#include "half.h"

namespace cf::gpu {

namespace {

namespace gcm = cmdbuf::gcm;
namespace args = cmdbuf::args;
using cmdbuf::Method;

uint32_t reg(const uint32_t* regs, Method m, uint32_t index) {
    return regs[cmdbuf::methodInfo(m).address(index) / 4];
}

std::string hex(uint64_t v) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "0x%llX", static_cast<unsigned long long>(v));
    return buf;
}

std::string formatName(uint32_t format) {
    const char* name = cmdbuf::enumName("TextureFormat", format);
    return name ? std::string(name) : "format " + hex(format);
}

// Texels are read with memcpy: surfaces and textures are only 4-byte (FP32: 16-byte) aligned
// by convention, and a byte offset from a command stream may be anything.
inline uint32_t load32(const uint8_t* p) {
    uint32_t v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
inline uint16_t load16(const uint8_t* p) {
    uint16_t v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// Coordinates beyond ±2^24 carry no fraction; clamping there keeps every later float → int
// conversion defined. NaN becomes 0 so a broken shader cannot reach undefined behaviour.
constexpr float kCoordLimit = 16777216.0f;
inline float sanitize(float u) { return u >= -kCoordLimit ? (u <= kCoordLimit ? u : kCoordLimit) : (u < -kCoordLimit ? -kCoordLimit : 0.0f); }

// floor() for |x| ≤ 2^24 + 1: a truncation and a fix-up (libm's floorf is a call without SSE4.1).
inline int32_t floorToInt(float x) {
    const auto i = static_cast<int32_t>(x);
    return static_cast<float>(i) > x ? i - 1 : i;
}
inline float floorF(float x) { return static_cast<float>(floorToInt(x)); }
// floor() for x ≥ −1 (texel coordinates after clampTexel): a truncation of a non-negative value.
inline int32_t floorFromMinus1(float x) { return static_cast<int32_t>(x + 1.0f) - 1; }

// The per-format texel decoders. kChannels is what the filter interpolates; expand() widens the
// filtered channels to {r, g, b, a} as texture.h documents for each format.
struct Argb8 {
    static constexpr int kChannels = 4;
    static constexpr uint32_t kBytes = 4;
    static void load(const uint8_t* p, float* c) {
        constexpr float k = 1.0f / 255.0f;
        const uint32_t w = load32(p);
        c[0] = static_cast<float>((w >> 16) & 0xFFu) * k;
        c[1] = static_cast<float>((w >> 8) & 0xFFu) * k;
        c[2] = static_cast<float>(w & 0xFFu) * k;
        c[3] = static_cast<float>(w >> 24) * k;
    }
    static void expand(const float* c, float* out) { std::copy_n(c, 4, out); }
    using Key = float;
    static Key key(const uint8_t* p) { return static_cast<float>((load32(p) >> 16) & 0xFFu) * (1.0f / 255.0f); }
};

struct Half4 {
    static constexpr int kChannels = 4;
    static constexpr uint32_t kBytes = 8;
    static void load(const uint8_t* p, float* c) {
        uint16_t h[4];
        std::memcpy(h, p, sizeof h);
        for (int i = 0; i < 4; ++i) c[i] = halfToFloat(h[i]);
    }
    static void expand(const float* c, float* out) { std::copy_n(c, 4, out); }
    using Key = float;
    static Key key(const uint8_t* p) { return halfToFloat(load16(p)); }
};

struct Float4 {
    static constexpr int kChannels = 4;
    static constexpr uint32_t kBytes = 16;
    static void load(const uint8_t* p, float* c) { std::memcpy(c, p, 16); }
    static void expand(const float* c, float* out) { std::copy_n(c, 4, out); }
    using Key = float;
    static Key key(const uint8_t* p) {
        float r;
        std::memcpy(&r, p, 4);
        return r;
    }
};

struct Float1 {
    static constexpr int kChannels = 1;
    static constexpr uint32_t kBytes = 4;
    static void load(const uint8_t* p, float* c) { std::memcpy(c, p, 4); }
    static void expand(const float* c, float* out) {
        out[0] = c[0];
        out[1] = out[2] = 0.0f;
        out[3] = 1.0f;
    }
    using Key = float;
    static Key key(const uint8_t* p) { return Float4::key(p); }
};

struct Depth24 {
    static constexpr int kChannels = 1;
    static constexpr uint32_t kBytes = 4;
    static constexpr uint32_t kMax = (1u << 24) - 1;
    using Key = uint32_t;
    static Key key(const uint8_t* p) { return load32(p) >> 8; }  // stencil in bits 7:0
    static void load(const uint8_t* p, float* c) { c[0] = static_cast<float>(key(p)) * (1.0f / kMax); }
    static void expand(const float* c, float* out) { std::fill_n(out, 4, c[0]); }
};

struct Depth16 {
    static constexpr int kChannels = 1;
    static constexpr uint32_t kBytes = 2;
    static constexpr uint32_t kMax = (1u << 16) - 1;
    using Key = uint32_t;
    static Key key(const uint8_t* p) { return load16(p); }
    static void load(const uint8_t* p, float* c) { c[0] = static_cast<float>(key(p)) * (1.0f / kMax); }
    static void expand(const float* c, float* out) { std::fill_n(out, 4, c[0]); }
};

// libgcm's zfunc values (like GL's 0x200..0x207) are a truth table: bit 0 passes when
// ref < texel, bit 1 when equal, bit 2 when greater — so LEQUAL (3) passes for ref <= texel.
// Depth formats compare fixed-point depths; colour formats (a program may compare against any
// unit) compare the red channel as a float.
template <typename Key>
inline float zfuncPasses(uint32_t zfunc, Key ref, Key texel) {
    const uint32_t outcome = (ref >= texel ? 1u : 0u) + (ref > texel ? 1u : 0u);
    return static_cast<float>((zfunc >> outcome) & 1u);
}

}  // namespace

// One axis of a lookup: texel indices and the weight of the second, after the wrap mode.
struct AxisTaps {
    int32_t i0 = 0, i1 = 0;
    float frac = 0;  // weight of i1
    bool border0 = false, border1 = false;
};

struct TextureSamplerOps {
    using S = TextureSampler;
    using Axis = S::Axis;

    [[gnu::always_inline]] static float fold(const Axis& a, float u) {
        u = sanitize(u);
        switch (a.fold) {
            case Axis::kRepeat: u -= floorF(u); break;
            case Axis::kMirror: {  // period 2: [0, 1] forward, [1, 2] backward
                const float t = u - 2.0f * floorF(u * 0.5f);
                u = t > 1.0f ? 2.0f - t : t;
                break;
            }
            case Axis::kMirrorOnce: u = std::fabs(u); break;
            case Axis::kNoFold: break;
        }
        if (a.clamp01) u = u > 0.0f ? (u < 1.0f ? u : 1.0f) : 0.0f;
        return u;
    }

    // Applies the edge rule to index i of an axis of n texels; false means the border colour.
    [[gnu::always_inline]] static bool resolve(const Axis& a, int32_t& i, int32_t n) {
        if (i >= 0 && i < n) return true;
        switch (a.edge) {
            case Axis::kWrapAround: i = i < 0 ? i + n : i - n; return true;  // folded: i ∈ [−1, n]
            case Axis::kClampIndex: i = i < 0 ? 0 : n - 1; return true;
            case Axis::kBorder: return false;
        }
        return false;
    }

    // x in texel units (texel i covers [i, i + 1)); clamped to [−1, n] so an index never leaves
    // [−1, n + 1], which keeps BORDER taps outside and every conversion defined.
    [[gnu::always_inline]] static float clampTexel(float x, float n) { return x >= -1.0f ? (x <= n ? x : n) : -1.0f; }

    [[gnu::always_inline]] static bool nearestIndex(const Axis& a, float u, int32_t n, float fn, int32_t& i) {
        i = floorFromMinus1(clampTexel(fold(a, u) * fn, fn));
        if (a.clamp01) {  // GL_CLAMP with a nearest filter never reaches the border
            i = std::clamp(i, 0, n - 1);
            return true;
        }
        return resolve(a, i, n);
    }

    [[gnu::always_inline]] static AxisTaps linearTaps(const Axis& a, float u, int32_t n, float fn) {
        const float x = clampTexel(fold(a, u) * fn - 0.5f, fn);
        AxisTaps t;
        t.i0 = floorFromMinus1(x);
        t.frac = x - static_cast<float>(t.i0);
        t.i1 = t.i0 + 1;
        t.border0 = !resolve(a, t.i0, n);
        t.border1 = !resolve(a, t.i1, n);
        return t;
    }

    static bool decodeAxis(uint32_t wrap, Axis* a) {
        switch (wrap) {
            case gcm::TextureWrap::WRAP: *a = {Axis::kRepeat, false, Axis::kWrapAround}; return true;
            case gcm::TextureWrap::MIRROR: *a = {Axis::kMirror, false, Axis::kClampIndex}; return true;
            case gcm::TextureWrap::CLAMP_TO_EDGE: *a = {Axis::kNoFold, false, Axis::kClampIndex}; return true;
            case gcm::TextureWrap::BORDER: *a = {Axis::kNoFold, false, Axis::kBorder}; return true;
            // GL_CLAMP: the coordinate is clamped to [0, 1]; a bilinear footprint at the edge then
            // reaches half a texel into the border. Nearest never leaves the texture (as clamp to edge).
            case gcm::TextureWrap::CLAMP: *a = {Axis::kNoFold, true, Axis::kBorder}; return true;
            case gcm::TextureWrap::MIRROR_ONCE_CLAMP_TO_EDGE: *a = {Axis::kMirrorOnce, false, Axis::kClampIndex}; return true;
            case gcm::TextureWrap::MIRROR_ONCE_BORDER: *a = {Axis::kMirrorOnce, false, Axis::kBorder}; return true;
            case gcm::TextureWrap::MIRROR_ONCE_CLAMP: *a = {Axis::kMirrorOnce, true, Axis::kBorder}; return true;
            default: return false;
        }
    }

    static float quadLod(const S& s, const float u[4], const float v[4]) {
        // Base-level texel differences across the quad's row (x) and column (y).
        const float dudx = (u[1] - u[0]) * s.m_lodScaleU, dvdx = (v[1] - v[0]) * s.m_lodScaleV;
        const float dudy = (u[2] - u[0]) * s.m_lodScaleU, dvdy = (v[2] - v[0]) * s.m_lodScaleV;
        const float lenX = dudx * dudx + dvdx * dvdx, lenY = dudy * dudy + dvdy * dvdy;
        return 0.5f * std::log2(std::max(lenX, lenY));  // log2 of the longer footprint side
    }

    static S::LodPlan plan(const S& s, float lod) {
        // The GL rule, whose filter names libgcm's mirror: bias, clamp to [minLod, maxLod]; λ ≤ 0
        // magnifies. A NaN LOD (degenerate derivatives) lands on minLod.
        float l = lod + s.m_bias;
        l = l >= s.m_minLod ? l : s.m_minLod;
        l = l <= s.m_maxLod ? l : s.m_maxLod;
        if (!(l > 0.0f)) return {0, 0, 0.0f, s.m_magLinear};
        const uint32_t last = s.m_levelCount - 1;
        switch (s.m_mip) {
            case S::MipMode::kNone: return {0, 0, 0.0f, s.m_minLinear};
            case S::MipMode::kNearest: {
                // GL's MIPMAP_NEAREST: level 0 up to λ = ½, else ⌈λ + ½⌉ − 1 (rounds ties down).
                const uint32_t d = l <= 0.5f ? 0u : static_cast<uint32_t>(std::ceil(l + 0.5f)) - 1u;
                const uint32_t level = std::min(d, last);
                return {level, level, 0.0f, s.m_minLinear};
            }
            case S::MipMode::kLinear: {
                if (l >= static_cast<float>(last)) return {last, last, 0.0f, s.m_minLinear};
                const auto d = static_cast<uint32_t>(l);
                return {d, d + 1, l - static_cast<float>(d), s.m_minLinear};
            }
        }
        return {0, 0, 0.0f, s.m_minLinear};
    }

    // The reference as the format's compare key. For depth formats it is converted to the
    // texture's fixed-point depth, rounding to nearest (the conversion the ROP applies when it
    // stores depth), so EQUAL matches a depth written from the same value; double keeps the
    // 24-bit product exact.
    template <typename F>
    static typename F::Key refKey(const S& s, float ref) {
        if constexpr (std::is_same_v<typename F::Key, uint32_t>) {
            const double r = ref >= 0.0f ? (ref <= 1.0f ? ref : 1.0f) : 0.0f;  // NaN → 0
            return static_cast<uint32_t>(r * s.m_depthMax + 0.5);
        } else {
            return ref;
        }
    }
    template <typename F>
    static typename F::Key borderKey(const S& s) {
        if constexpr (std::is_same_v<typename F::Key, uint32_t>) return s.m_borderDepth;
        else return s.m_border[0];
    }

    static uint64_t tapsOf(const S::LodPlan& p) { return (p.linear ? 4u : 1u) * (p.blend > 0.0f ? 2u : 1u); }

    template <typename F>
    [[gnu::always_inline]] static void fetch(const S& s, const S::Level& level, int32_t x, int32_t y, bool border, float* c) {
        if (border) [[unlikely]] {
            std::copy_n(s.m_border, F::kChannels, c);
            return;
        }
        F::load(level.base + static_cast<size_t>(y) * s.m_pitch + static_cast<size_t>(x) * F::kBytes, c);
    }

    template <typename F>
    [[gnu::always_inline]] static void nearest(const S& s, const S::Level& level, float u, float v, float* c) {
        int32_t x, y;
        const bool inS = nearestIndex(s.m_s, u, level.width, level.fWidth, x);
        const bool inT = nearestIndex(s.m_t, v, level.height, level.fHeight, y);
        fetch<F>(s, level, x, y, !(inS && inT), c);
    }

    template <typename F>
    [[gnu::always_inline]] static void bilinear(const S& s, const S::Level& level, float u, float v, float* c) {
        const AxisTaps ts = linearTaps(s.m_s, u, level.width, level.fWidth);
        const AxisTaps tt = linearTaps(s.m_t, v, level.height, level.fHeight);
        // Zeroed because GCC cannot see that every path below fills them (-Wmaybe-uninitialized
        // under the sanitizer builds); the stores are cheap.
        float c00[4] = {}, c10[4] = {}, c01[4] = {}, c11[4] = {};
        if (!(ts.border0 | ts.border1 | tt.border0 | tt.border1)) [[likely]] {
            const uint8_t* row0 = level.base + static_cast<size_t>(tt.i0) * s.m_pitch;
            const uint8_t* row1 = level.base + static_cast<size_t>(tt.i1) * s.m_pitch;
            const size_t x0 = static_cast<size_t>(ts.i0) * F::kBytes, x1 = static_cast<size_t>(ts.i1) * F::kBytes;
            F::load(row0 + x0, c00);
            F::load(row0 + x1, c10);
            F::load(row1 + x0, c01);
            F::load(row1 + x1, c11);
        } else {
            fetch<F>(s, level, ts.i0, tt.i0, ts.border0 || tt.border0, c00);
            fetch<F>(s, level, ts.i1, tt.i0, ts.border1 || tt.border0, c10);
            fetch<F>(s, level, ts.i0, tt.i1, ts.border0 || tt.border1, c01);
            fetch<F>(s, level, ts.i1, tt.i1, ts.border1 || tt.border1, c11);
        }
        const float fx = ts.frac, fy = tt.frac;
        for (int k = 0; k < F::kChannels; ++k) {
            const float top = c00[k] + (c10[k] - c00[k]) * fx;
            const float bottom = c01[k] + (c11[k] - c01[k]) * fx;
            c[k] = top + (bottom - top) * fy;
        }
    }

    template <typename F>
    [[gnu::always_inline]] static void filterLevel(const S& s, const S::LodPlan& p, uint32_t level, float u, float v, float* c) {
        if (p.linear) bilinear<F>(s, s.m_levels[level], u, v, c);
        else nearest<F>(s, s.m_levels[level], u, v, c);
    }

    template <typename F>
    static void samplePlanned(const S& s, const S::LodPlan& p, float u, float v, float out[4]) {
        u *= s.m_uScale;
        v *= s.m_vScale;
        float c[4];
        filterLevel<F>(s, p, p.level0, u, v, c);
        if (p.blend > 0.0f) {
            float c1[4];
            filterLevel<F>(s, p, p.level1, u, v, c1);
            for (int k = 0; k < F::kChannels; ++k) c[k] += (c1[k] - c[k]) * p.blend;
        }
        F::expand(c, out);
    }

    template <typename F>
    static void sampleQuad(const S& s, const S::LodPlan& p, const float u[4], const float v[4], float out[4][4]) {
#if defined(__SSE2__)
        if constexpr (std::is_same_v<F, Argb8>) {
            if (p.blend == 0.0f && simdAxis(s.m_s) && simdAxis(s.m_t)) return sampleQuadArgb8(s, p, u, v, out);
        }
#endif
        for (int i = 0; i < 4; ++i) samplePlanned<F>(s, p, u[i], v[i], out[i]);
    }

    template <typename F>
    [[gnu::always_inline]] static typename F::Key texelKey(const S& s, const S::Level& level, int32_t x, int32_t y, bool border) {
        if (border) [[unlikely]] return borderKey<F>(s);
        return F::key(level.base + static_cast<size_t>(y) * s.m_pitch + static_cast<size_t>(x) * F::kBytes);
    }

    // Hardware PCF: the four texels of the bilinear footprint are compared first and the pass
    // results filtered with the bilinear weights (NVIDIA's depth-texture compare, which the RSX
    // inherits from the G70); a nearest filter compares one texel.
    template <typename F>
    static float compare(const S& s, bool linear, float u, float v, float ref) {
        const S::Level& level = s.m_levels[0];
        const uint32_t zf = s.m_desc.zfunc;
        const typename F::Key r = refKey<F>(s, ref);
        u *= s.m_uScale;
        v *= s.m_vScale;
        if (!linear) {
            int32_t x, y;
            const bool inS = nearestIndex(s.m_s, u, level.width, level.fWidth, x);
            const bool inT = nearestIndex(s.m_t, v, level.height, level.fHeight, y);
            return zfuncPasses(zf, r, texelKey<F>(s, level, x, y, !(inS && inT)));
        }
        const AxisTaps ts = linearTaps(s.m_s, u, level.width, level.fWidth);
        const AxisTaps tt = linearTaps(s.m_t, v, level.height, level.fHeight);
        const float p00 = zfuncPasses(zf, r, texelKey<F>(s, level, ts.i0, tt.i0, ts.border0 || tt.border0));
        const float p10 = zfuncPasses(zf, r, texelKey<F>(s, level, ts.i1, tt.i0, ts.border1 || tt.border0));
        const float p01 = zfuncPasses(zf, r, texelKey<F>(s, level, ts.i0, tt.i1, ts.border0 || tt.border1));
        const float p11 = zfuncPasses(zf, r, texelKey<F>(s, level, ts.i1, tt.i1, ts.border1 || tt.border1));
        const float top = p00 + (p10 - p00) * ts.frac;
        const float bottom = p01 + (p11 - p01) * ts.frac;
        return top + (bottom - top) * tt.frac;
    }

    template <typename F>
    static void compareQuad(const S& s, bool linear, const float u[4], const float v[4], const float ref[4], float out[4]) {
#if defined(__SSE2__)
        if constexpr (std::is_same_v<typename F::Key, uint32_t>) {
            if (linear && simdAxis(s.m_s) && simdAxis(s.m_t)) return compareQuadLinear<F>(s, u, v, ref, out);
        }
#endif
        for (int i = 0; i < 4; ++i) out[i] = compare<F>(s, linear, u[i], v[i], ref[i]);
    }

#if defined(__SSE2__)
    // The quad's four pixels at once: linearTaps and the PCF filter in SSE2 lanes, the same
    // operations per lane as compare() (texel fetches stay scalar). Depth formats (24- and
    // 16-bit keys, so signed 32-bit compares are exact), folds other than mirroring.
    static bool simdAxis(const Axis& a) { return a.fold == Axis::kNoFold || a.fold == Axis::kRepeat; }

    struct AxisTaps4 {
        __m128i i0, i1;
        __m128 frac;
        __m128i border0, border1;  // all-ones lanes: the tap is the border
    };
    static __m128 select(__m128 m, __m128 a, __m128 b) { return _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b)); }
    static __m128i select(__m128i m, __m128i a, __m128i b) { return _mm_or_si128(_mm_and_si128(m, a), _mm_andnot_si128(m, b)); }
    static __m128i resolve4(const Axis& a, __m128i i, int32_t n, __m128i* border) {
        const __m128i nv = _mm_set1_epi32(n);
        const __m128i below = _mm_cmplt_epi32(i, _mm_setzero_si128()), above = _mm_cmpgt_epi32(i, _mm_set1_epi32(n - 1));
        *border = _mm_setzero_si128();
        switch (a.edge) {
            case Axis::kWrapAround: return select(below, _mm_add_epi32(i, nv), select(above, _mm_sub_epi32(i, nv), i));
            case Axis::kClampIndex: return select(below, _mm_setzero_si128(), select(above, _mm_set1_epi32(n - 1), i));
            case Axis::kBorder: *border = _mm_or_si128(below, above); return i;
        }
        return i;
    }
    // fold() on four coordinates (sanitize, the fold, GL_CLAMP's clamp).
    static __m128 fold4(const Axis& a, __m128 u) {
        // sanitize(): within ±2^24, NaN → 0.
        const __m128 limit = _mm_set1_ps(kCoordLimit), negLimit = _mm_set1_ps(-kCoordLimit);
        u = select(_mm_cmpge_ps(u, negLimit), select(_mm_cmple_ps(u, limit), u, limit),
                   _mm_and_ps(_mm_cmplt_ps(u, negLimit), negLimit));
        if (a.fold == Axis::kRepeat) {  // u − floorF(u)
            const __m128 t = _mm_cvtepi32_ps(_mm_cvttps_epi32(u));
            const __m128 f = _mm_sub_ps(t, _mm_and_ps(_mm_cmpgt_ps(t, u), _mm_set1_ps(1.0f)));
            u = _mm_sub_ps(u, f);
        }
        // GL_CLAMP: u > 0 ? min(u, 1) : 0 (maxps gives +0 for −0).
        if (a.clamp01) u = _mm_min_ps(_mm_max_ps(u, _mm_setzero_ps()), _mm_set1_ps(1.0f));
        return u;
    }
    // clampTexel(x, n): no NaN is left after fold4, so max / min are its comparisons.
    static __m128 clampTexel4(__m128 x, float fn) { return _mm_min_ps(_mm_max_ps(x, _mm_set1_ps(-1.0f)), _mm_set1_ps(fn)); }
    static __m128i floorFromMinus1x4(__m128 x) {
        return _mm_sub_epi32(_mm_cvttps_epi32(_mm_add_ps(x, _mm_set1_ps(1.0f))), _mm_set1_epi32(1));
    }
    // nearestIndex() on four coordinates; border lanes all-ones.
    static __m128i nearestIndex4(const Axis& a, __m128 u, int32_t n, float fn, __m128i* border) {
        __m128i i = floorFromMinus1x4(clampTexel4(_mm_mul_ps(fold4(a, u), _mm_set1_ps(fn)), fn));
        if (a.clamp01) {  // GL_CLAMP with a nearest filter never reaches the border
            const __m128i below = _mm_cmplt_epi32(i, _mm_setzero_si128()), above = _mm_cmpgt_epi32(i, _mm_set1_epi32(n - 1));
            *border = _mm_setzero_si128();
            return select(below, _mm_setzero_si128(), select(above, _mm_set1_epi32(n - 1), i));
        }
        return resolve4(a, i, n, border);
    }
    // Argb8::load into the lanes r, g, b, a: the same conversion and scale per channel.
    static __m128 loadArgb8(const uint8_t* p) {
        const __m128i w = _mm_cvtsi32_si128(static_cast<int>(load32(p)));
        const __m128i bytes = _mm_unpacklo_epi16(_mm_unpacklo_epi8(w, _mm_setzero_si128()), _mm_setzero_si128());
        const __m128i rgba = _mm_shuffle_epi32(bytes, _MM_SHUFFLE(3, 0, 1, 2));
        return _mm_mul_ps(_mm_cvtepi32_ps(rgba), _mm_set1_ps(1.0f / 255.0f));
    }
    // sampleQuad for A8R8G8B8 at one level: texel indices and weights of the four pixels in lanes,
    // each pixel's four channels filtered in the lanes of one vector.
    static void sampleQuadArgb8(const S& s, const S::LodPlan& p, const float u[4], const float v[4], float out[4][4]) {
        const S::Level& level = s.m_levels[p.level0];
        const __m128 uv = _mm_mul_ps(_mm_loadu_ps(u), _mm_set1_ps(s.m_uScale));
        const __m128 vv = _mm_mul_ps(_mm_loadu_ps(v), _mm_set1_ps(s.m_vScale));
        const __m128 border = _mm_loadu_ps(s.m_border);
        auto texel = [&](int32_t x, int32_t y, bool outside) {
            if (outside) [[unlikely]] return border;
            return loadArgb8(level.base + static_cast<size_t>(y) * s.m_pitch + static_cast<size_t>(x) * 4);
        };
        alignas(16) int32_t x0[4], y0[4], bs[4], bt[4];
        if (!p.linear) {
            __m128i borderS, borderT;
            _mm_store_si128(reinterpret_cast<__m128i*>(x0), nearestIndex4(s.m_s, uv, level.width, level.fWidth, &borderS));
            _mm_store_si128(reinterpret_cast<__m128i*>(y0), nearestIndex4(s.m_t, vv, level.height, level.fHeight, &borderT));
            _mm_store_si128(reinterpret_cast<__m128i*>(bs), _mm_or_si128(borderS, borderT));
            for (int i = 0; i < 4; ++i) _mm_storeu_ps(out[i], texel(x0[i], y0[i], bs[i] != 0));
            return;
        }
        const AxisTaps4 ts = linearTaps4(s.m_s, uv, level.width, level.fWidth);
        const AxisTaps4 tt = linearTaps4(s.m_t, vv, level.height, level.fHeight);
        alignas(16) int32_t x1[4], y1[4], bs1[4], bt1[4];
        alignas(16) float fx[4], fy[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(x0), ts.i0);
        _mm_store_si128(reinterpret_cast<__m128i*>(x1), ts.i1);
        _mm_store_si128(reinterpret_cast<__m128i*>(y0), tt.i0);
        _mm_store_si128(reinterpret_cast<__m128i*>(y1), tt.i1);
        _mm_store_si128(reinterpret_cast<__m128i*>(bs), ts.border0);
        _mm_store_si128(reinterpret_cast<__m128i*>(bs1), ts.border1);
        _mm_store_si128(reinterpret_cast<__m128i*>(bt), tt.border0);
        _mm_store_si128(reinterpret_cast<__m128i*>(bt1), tt.border1);
        _mm_store_ps(fx, ts.frac);
        _mm_store_ps(fy, tt.frac);
        for (int i = 0; i < 4; ++i) {
            const __m128 c00 = texel(x0[i], y0[i], (bs[i] | bt[i]) != 0), c10 = texel(x1[i], y0[i], (bs1[i] | bt[i]) != 0);
            const __m128 c01 = texel(x0[i], y1[i], (bs[i] | bt1[i]) != 0), c11 = texel(x1[i], y1[i], (bs1[i] | bt1[i]) != 0);
            const __m128 wx = _mm_set1_ps(fx[i]), wy = _mm_set1_ps(fy[i]);
            const __m128 top = _mm_add_ps(c00, _mm_mul_ps(_mm_sub_ps(c10, c00), wx));
            const __m128 bottom = _mm_add_ps(c01, _mm_mul_ps(_mm_sub_ps(c11, c01), wx));
            _mm_storeu_ps(out[i], _mm_add_ps(top, _mm_mul_ps(_mm_sub_ps(bottom, top), wy)));
        }
    }

    static AxisTaps4 linearTaps4(const Axis& a, __m128 u, int32_t n, float fn) {
        u = fold4(a, u);
        __m128 x = _mm_sub_ps(_mm_mul_ps(u, _mm_set1_ps(fn)), _mm_set1_ps(0.5f));
        x = clampTexel4(x, fn);
        AxisTaps4 t;
        t.i0 = floorFromMinus1x4(x);
        t.frac = _mm_sub_ps(x, _mm_cvtepi32_ps(t.i0));
        t.i1 = _mm_add_epi32(t.i0, _mm_set1_epi32(1));
        t.i0 = resolve4(a, t.i0, n, &t.border0);
        t.i1 = resolve4(a, t.i1, n, &t.border1);
        return t;
    }

    template <typename F>
    static void compareQuadLinear(const S& s, const float u[4], const float v[4], const float ref[4], float out[4]) {
        const S::Level& level = s.m_levels[0];
        const uint32_t zf = s.m_desc.zfunc;
        const __m128 uv = _mm_mul_ps(_mm_loadu_ps(u), _mm_set1_ps(s.m_uScale));
        const __m128 vv = _mm_mul_ps(_mm_loadu_ps(v), _mm_set1_ps(s.m_vScale));
        const AxisTaps4 ts = linearTaps4(s.m_s, uv, level.width, level.fWidth);
        const AxisTaps4 tt = linearTaps4(s.m_t, vv, level.height, level.fHeight);
        alignas(16) int32_t x0[4], x1[4], y0[4], y1[4], b[4][4];
        _mm_store_si128(reinterpret_cast<__m128i*>(x0), ts.i0);
        _mm_store_si128(reinterpret_cast<__m128i*>(x1), ts.i1);
        _mm_store_si128(reinterpret_cast<__m128i*>(y0), tt.i0);
        _mm_store_si128(reinterpret_cast<__m128i*>(y1), tt.i1);
        _mm_store_si128(reinterpret_cast<__m128i*>(b[0]), _mm_or_si128(ts.border0, tt.border0));
        _mm_store_si128(reinterpret_cast<__m128i*>(b[1]), _mm_or_si128(ts.border1, tt.border0));
        _mm_store_si128(reinterpret_cast<__m128i*>(b[2]), _mm_or_si128(ts.border0, tt.border1));
        _mm_store_si128(reinterpret_cast<__m128i*>(b[3]), _mm_or_si128(ts.border1, tt.border1));
        // The keys go into vectors from registers: a vector load of four scalar stores just made
        // would stall (no store forwarding).
        auto keys = [&](const int32_t* xs, const int32_t* ys, const int32_t* border) {
            auto one = [&](int i) { return static_cast<int32_t>(texelKey<F>(s, level, xs[i], ys[i], border[i] != 0)); };
            return _mm_setr_epi32(one(0), one(1), one(2), one(3));
        };
        const __m128i key[4] = {keys(x0, y0, b[0]), keys(x1, y0, b[1]), keys(x0, y1, b[2]), keys(x1, y1, b[3])};
        // zfuncPasses: bit 0 of zfunc passes ref < texel, bit 1 equal, bit 2 greater; 1.0 or 0.0.
        const __m128i lessOk = _mm_set1_epi32((zf & 1u) ? -1 : 0), equalOk = _mm_set1_epi32((zf & 2u) ? -1 : 0),
                      greaterOk = _mm_set1_epi32((zf & 4u) ? -1 : 0);
        const __m128i rv = _mm_setr_epi32(static_cast<int32_t>(refKey<F>(s, ref[0])), static_cast<int32_t>(refKey<F>(s, ref[1])),
                                          static_cast<int32_t>(refKey<F>(s, ref[2])), static_cast<int32_t>(refKey<F>(s, ref[3])));
        __m128 p[4];
        for (int k = 0; k < 4; ++k) {
            const __m128i t = key[k];
            const __m128i pass = _mm_or_si128(_mm_or_si128(_mm_and_si128(_mm_cmplt_epi32(rv, t), lessOk), _mm_and_si128(_mm_cmpeq_epi32(rv, t), equalOk)),
                                              _mm_and_si128(_mm_cmpgt_epi32(rv, t), greaterOk));
            p[k] = _mm_and_ps(_mm_castsi128_ps(pass), _mm_set1_ps(1.0f));
        }
        const __m128 top = _mm_add_ps(p[0], _mm_mul_ps(_mm_sub_ps(p[1], p[0]), ts.frac));
        const __m128 bottom = _mm_add_ps(p[2], _mm_mul_ps(_mm_sub_ps(p[3], p[2]), ts.frac));
        _mm_storeu_ps(out, _mm_add_ps(top, _mm_mul_ps(_mm_sub_ps(bottom, top), tt.frac)));
    }
#endif
};

TextureDesc TextureDesc::fromRegisters(const uint32_t* regs, uint32_t unit) {
    CHECK_LT(unit, 16u);
    TextureDesc d;
    d.unit = unit;
    d.offset = reg(regs, Method::NV4097_SET_TEXTURE_OFFSET, unit);

    const auto format = args::NV4097_SET_TEXTURE_FORMAT::unpack(reg(regs, Method::NV4097_SET_TEXTURE_FORMAT, unit));
    // The field is location + 1 (LocationPlus1). An invalid 0 or 3 is kept as a value outside
    // the enum, which translate() rejects and bind() names.
    d.location = static_cast<Location>(format.location - 1u);
    d.cubemap = format.cubemap;
    d.dimension = format.dimension;
    d.format = format.format;
    d.linear = format.linear;
    d.unnormalized = format.unnormalized;
    d.levels = format.mipmap;

    const auto address = args::NV4097_SET_TEXTURE_ADDRESS::unpack(reg(regs, Method::NV4097_SET_TEXTURE_ADDRESS, unit));
    d.wrapS = address.wrap_s;
    d.wrapT = address.wrap_t;
    d.zfunc = address.zfunc;

    const auto control0 = args::NV4097_SET_TEXTURE_CONTROL0::unpack(reg(regs, Method::NV4097_SET_TEXTURE_CONTROL0, unit));
    d.enabled = control0.enable;
    d.minLod = static_cast<float>(control0.min_lod) / 256.0f;  // unsigned 4.8
    d.maxLod = static_cast<float>(control0.max_lod) / 256.0f;

    const auto filter = args::NV4097_SET_TEXTURE_FILTER::unpack(reg(regs, Method::NV4097_SET_TEXTURE_FILTER, unit));
    d.minFilter = filter.min;
    d.magFilter = filter.mag;
    d.convolution = filter.conv;
    // Signed 5.8 in bits 12:0 (two's complement, sign bit 12): sign-extend from 13 bits.
    const int32_t bias = static_cast<int32_t>(filter.bias << 19) >> 19;
    d.lodBias = static_cast<float>(bias) / 256.0f;

    const auto rect = args::NV4097_SET_TEXTURE_IMAGE_RECT::unpack(reg(regs, Method::NV4097_SET_TEXTURE_IMAGE_RECT, unit));
    d.width = rect.width;
    d.height = rect.height;
    d.pitch = args::NV4097_SET_TEXTURE_CONTROL3::unpack(reg(regs, Method::NV4097_SET_TEXTURE_CONTROL3, unit)).pitch;
    d.borderColor = reg(regs, Method::NV4097_SET_TEXTURE_BORDER_COLOR, unit);
    return d;
}

bool TextureDesc::isShadowCompare() const {
    const bool depth = format == gcm::TextureFormat::DEPTH24_D8 || format == gcm::TextureFormat::DEPTH24_D8_FLOAT ||
                       format == gcm::TextureFormat::DEPTH16 || format == gcm::TextureFormat::DEPTH16_FLOAT;
    return depth && zfunc > gcm::TextureZfunc::NEVER && zfunc < gcm::TextureZfunc::ALWAYS;
}

bool TextureSampler::bind(const TextureDesc& desc, const RsxMemory& memory, std::string* error) {
    m_base = nullptr;
    auto fail = [&](const std::string& why) {
        if (error)
            *error = "texture unit " + std::to_string(desc.unit) + " (" + formatName(desc.format) + ", " +
                     std::to_string(desc.width) + "x" + std::to_string(desc.height) + "): " + why;
        return false;
    };

    uint32_t bytesPerTexel = 0;
    switch (desc.format) {
        case gcm::TextureFormat::A8R8G8B8: m_kind = Kind::kArgb8; bytesPerTexel = 4; break;
        case gcm::TextureFormat::W16_Z16_Y16_X16_FLOAT: m_kind = Kind::kHalf4; bytesPerTexel = 8; break;
        case gcm::TextureFormat::W32_Z32_Y32_X32_FLOAT: m_kind = Kind::kFloat4; bytesPerTexel = 16; break;
        case gcm::TextureFormat::X32_FLOAT: m_kind = Kind::kFloat1; bytesPerTexel = 4; break;
        case gcm::TextureFormat::DEPTH24_D8: m_kind = Kind::kDepth24; bytesPerTexel = 4; break;
        case gcm::TextureFormat::DEPTH16: m_kind = Kind::kDepth16; bytesPerTexel = 2; break;
        default:
            return fail("unsupported format (A8R8G8B8, W16_Z16_Y16_X16_FLOAT, W32_Z32_Y32_X32_FLOAT, X32_FLOAT, "
                        "DEPTH24_D8 and DEPTH16 are)");
    }
    if (!desc.linear) return fail("swizzled layout is not supported: set the linear (LN) bit of TEXTURE_FORMAT");
    if (desc.cubemap || (desc.dimension != 1 && desc.dimension != 2))
        return fail(desc.cubemap ? std::string("cube maps are not supported")
                                 : "dimension " + std::to_string(desc.dimension) + " is not supported (2D only)");
    if (desc.location != Location::kLocal && desc.location != Location::kMain)
        return fail("TEXTURE_FORMAT location " + std::to_string(static_cast<uint32_t>(desc.location) + 1u) +
                    " is neither LOCAL (1) nor MAIN (2)");
    if (desc.width == 0 || desc.height == 0 || desc.levels == 0)
        return fail("zero size or mipmap count (" + std::to_string(desc.levels) + " levels)");
    if (desc.pitch < uint64_t{desc.width} * bytesPerTexel)
        return fail("pitch " + std::to_string(desc.pitch) + " is less than a row of " +
                    std::to_string(uint64_t{desc.width} * bytesPerTexel) + " bytes");

    // The convolution filters (CONVOLUTION_MIN / _MAG with TEXTURE_FILTER's kernel) resolve a
    // 2× super-sampled surface as Killzone 2 did (quincunx): see convolve().
    m_convolution = 0;
    const bool convMin = desc.minFilter == gcm::TextureMinFilter::CONVOLUTION_MIN;
    const bool convMag = desc.magFilter == gcm::TextureMagFilter::CONVOLUTION_MAG;
    if (convMin || convMag) {
        if (!convMin || !convMag) return fail("a convolution filter needs both CONVOLUTION_MIN and CONVOLUTION_MAG");
        if (desc.convolution != gcm::TextureConvolution::QUINCUNX && desc.convolution != gcm::TextureConvolution::QUINCUNX_ALT)
            return fail("convolution kernel " + std::to_string(desc.convolution) +
                        " is not supported (QUINCUNX = 1 and QUINCUNX_ALT = 3 are; GAUSSIAN is not)");
        if (m_kind != Kind::kArgb8) return fail("the convolution filters read A8R8G8B8 surfaces only");
        if (desc.width < 2 || desc.width % 2 != 0)
            return fail("a convolution filter reads a 2x super-sampled surface: the width must be even");
        m_convolution = desc.convolution;
    }
    switch (m_convolution ? static_cast<uint32_t>(gcm::TextureMinFilter::NEAREST) : desc.minFilter) {
        case gcm::TextureMinFilter::NEAREST: m_minLinear = false; m_mip = MipMode::kNone; break;
        case gcm::TextureMinFilter::LINEAR: m_minLinear = true; m_mip = MipMode::kNone; break;
        // libgcm names the texel filter, then the mip filter: LINEAR_NEAREST is GL_LINEAR_MIPMAP_NEAREST.
        case gcm::TextureMinFilter::NEAREST_NEAREST: m_minLinear = false; m_mip = MipMode::kNearest; break;
        case gcm::TextureMinFilter::LINEAR_NEAREST: m_minLinear = true; m_mip = MipMode::kNearest; break;
        case gcm::TextureMinFilter::NEAREST_LINEAR: m_minLinear = false; m_mip = MipMode::kLinear; break;
        case gcm::TextureMinFilter::LINEAR_LINEAR: m_minLinear = true; m_mip = MipMode::kLinear; break;
        default: return fail("min filter " + std::to_string(desc.minFilter) + " is not supported (convolution or invalid)");
    }
    switch (m_convolution ? static_cast<uint32_t>(gcm::TextureMagFilter::NEAREST) : desc.magFilter) {
        case gcm::TextureMagFilter::NEAREST: m_magLinear = false; break;
        case gcm::TextureMagFilter::LINEAR: m_magLinear = true; break;
        default: return fail("mag filter " + std::to_string(desc.magFilter) + " is not supported (convolution or invalid)");
    }
    if (!TextureSamplerOps::decodeAxis(desc.wrapS, &m_s) || !TextureSamplerOps::decodeAxis(desc.wrapT, &m_t))
        return fail("wrap mode " + std::to_string(desc.wrapS) + "/" + std::to_string(desc.wrapT) + " is not a TextureWrap");

    // The mip chain stops at 1×1 even if TEXTURE_FORMAT asks for more levels.
    uint32_t chain = 1;
    while (chain < kMaxLevels && ((desc.width >> chain) | (desc.height >> chain)) != 0) ++chain;
    m_levelCount = std::min(desc.levels, chain);

    // Level i starts right after level i − 1 (texture.h); the last level needs only its last
    // row's texels, so a tightly packed texture at the end of memory is accepted.
    std::array<uint64_t, kMaxLevels> levelOffsets{};
    uint64_t levelOffset = 0, end = 0;
    for (uint32_t i = 0; i < m_levelCount; ++i) {
        const uint32_t w = std::max(1u, desc.width >> i), h = std::max(1u, desc.height >> i);
        levelOffsets[i] = levelOffset;
        end = levelOffset + uint64_t{desc.pitch} * (h - 1) + uint64_t{w} * bytesPerTexel;
        m_levels[i] = Level{nullptr, static_cast<int32_t>(w), static_cast<int32_t>(h), static_cast<float>(w), static_cast<float>(h)};
        levelOffset += uint64_t{desc.pitch} * h;
    }
    const uint8_t* base = end <= SIZE_MAX ? memory.translate(desc.location, desc.offset, static_cast<size_t>(end)) : nullptr;
    if (!base)
        return fail(std::string(desc.location == Location::kLocal ? "local" : "main") + " memory [" + hex(desc.offset) +
                    ", " + hex(desc.offset + end) + ") of " + std::to_string(m_levelCount) +
                    " levels is outside the simulated memory");
    for (uint32_t i = 0; i < m_levelCount; ++i) m_levels[i].base = base + levelOffsets[i];

    m_desc = desc;
    m_pitch = desc.pitch;
    m_uScale = desc.unnormalized ? 1.0f / static_cast<float>(desc.width) : 1.0f;
    m_vScale = desc.unnormalized ? 1.0f / static_cast<float>(desc.height) : 1.0f;
    m_lodScaleU = static_cast<float>(desc.width) * m_uScale;
    m_lodScaleV = static_cast<float>(desc.height) * m_vScale;
    m_minLod = desc.minLod;
    m_maxLod = desc.maxLod;
    m_bias = desc.lodBias;

    // The border colour is 0xAARRGGBB. Depth formats read it as a texel of their own layout
    // (bits 31:8 for DEPTH24_D8, 31:16 for DEPTH16), so 0xFFFFFFFF is the far plane and a
    // BORDER-wrapped shadow map with LEQUAL is lit outside its area.
    const uint32_t bc = desc.borderColor;
    m_depthMax = 0;
    switch (m_kind) {
        case Kind::kDepth24: m_depthMax = Depth24::kMax; m_borderDepth = bc >> 8; break;
        case Kind::kDepth16: m_depthMax = Depth16::kMax; m_borderDepth = bc >> 16; break;
        default: m_borderDepth = 0; break;
    }
    if (m_depthMax != 0) {
        std::fill_n(m_border, 4, static_cast<float>(m_borderDepth) / static_cast<float>(m_depthMax));
    } else {
        // Formats with fewer channels take the border's leading ones (X32: red).
        Argb8::load(reinterpret_cast<const uint8_t*>(&bc), m_border);
    }
    m_base = base;
    return true;
}

// The quincunx-like resolve of a 2× super-sampled A8R8G8B8 surface (2 samples side by side per
// pixel; sample 0 near the pixel's top-left, sample 1 near its bottom-right — docs/GPU_EMU.md
// "MSAA"): the pixel at (u, v) gets ½ of its sample 0 and ⅛ of each of the four sample-1s around
// that sample — its own and those of the pixels to its left, above and above-left (QUINCUNX), or
// to its right, below and below-right (QUINCUNX_ALT). Neighbours past the edge are clamped.
// Five taps; no mip levels, the address modes are not used (the kernel clamps).
void TextureSampler::convolve(float u, float v, float out[4]) {
    const Level& l = m_levels[0];
    const int32_t pixels = l.width / 2;
    const float fx = u * m_uScale * l.fWidth * 0.5f, fy = v * m_vScale * l.fHeight;
    // Not finite or far outside: clamp like any coordinate (NaN goes to 0).
    const int32_t px = fx > 0 ? static_cast<int32_t>(std::min(fx, static_cast<float>(pixels - 1))) : 0;
    const int32_t py = fy > 0 ? static_cast<int32_t>(std::min(fy, l.fHeight - 1.0f)) : 0;
    const int32_t d = m_convolution == gcm::TextureConvolution::QUINCUNX ? -1 : 1;
    auto texel = [&](int32_t x, int32_t y, int32_t sample, float w, float* acc) {
        x = std::clamp(x, 0, pixels - 1), y = std::clamp(y, 0, l.height - 1);
        float c[4];
        Argb8::load(l.base + static_cast<size_t>(y) * m_pitch + (static_cast<size_t>(x) * 2 + static_cast<size_t>(sample)) * 4, c);
        for (int i = 0; i < 4; ++i) acc[i] += c[i] * w;
    };
    float acc[4] = {0, 0, 0, 0};
    texel(px, py, 0, 0.5f, acc);
    texel(px, py, 1, 0.125f, acc);
    texel(px + d, py, 1, 0.125f, acc);
    texel(px, py + d, 1, 0.125f, acc);
    texel(px + d, py + d, 1, 0.125f, acc);
    std::copy_n(acc, 4, out);
}

void TextureSampler::sampleQuad(const float u[4], const float v[4], float out[4][4]) {
    DCHECK(bound());
    if (m_convolution) {
        m_taps += 4 * 5;
        for (int p = 0; p < 4; ++p) convolve(u[p], v[p], out[p]);
        return;
    }
    const LodPlan p = TextureSamplerOps::plan(*this, TextureSamplerOps::quadLod(*this, u, v));
    m_taps += 4 * TextureSamplerOps::tapsOf(p);
    // One format dispatch per quad; the kernels below are specialised per format.
    switch (m_kind) {
        case Kind::kArgb8: TextureSamplerOps::sampleQuad<Argb8>(*this, p, u, v, out); break;
        case Kind::kHalf4: TextureSamplerOps::sampleQuad<Half4>(*this, p, u, v, out); break;
        case Kind::kFloat4: TextureSamplerOps::sampleQuad<Float4>(*this, p, u, v, out); break;
        case Kind::kFloat1: TextureSamplerOps::sampleQuad<Float1>(*this, p, u, v, out); break;
        case Kind::kDepth24: TextureSamplerOps::sampleQuad<Depth24>(*this, p, u, v, out); break;
        case Kind::kDepth16: TextureSamplerOps::sampleQuad<Depth16>(*this, p, u, v, out); break;
    }
}

void TextureSampler::sample(float u, float v, float lod, float out[4]) {
    DCHECK(bound());
    if (m_convolution) {
        m_taps += 5;
        convolve(u, v, out);
        return;
    }
    const LodPlan p = TextureSamplerOps::plan(*this, lod);
    m_taps += TextureSamplerOps::tapsOf(p);
    switch (m_kind) {
        case Kind::kArgb8: TextureSamplerOps::samplePlanned<Argb8>(*this, p, u, v, out); break;
        case Kind::kHalf4: TextureSamplerOps::samplePlanned<Half4>(*this, p, u, v, out); break;
        case Kind::kFloat4: TextureSamplerOps::samplePlanned<Float4>(*this, p, u, v, out); break;
        case Kind::kFloat1: TextureSamplerOps::samplePlanned<Float1>(*this, p, u, v, out); break;
        case Kind::kDepth24: TextureSamplerOps::samplePlanned<Depth24>(*this, p, u, v, out); break;
        case Kind::kDepth16: TextureSamplerOps::samplePlanned<Depth16>(*this, p, u, v, out); break;
    }
}

float TextureSampler::compare(float u, float v, float ref) {
    DCHECK(bound());
    m_taps += m_magLinear ? 4 : 1;
    switch (m_kind) {
        case Kind::kArgb8: return TextureSamplerOps::compare<Argb8>(*this, m_magLinear, u, v, ref);
        case Kind::kHalf4: return TextureSamplerOps::compare<Half4>(*this, m_magLinear, u, v, ref);
        case Kind::kFloat4: return TextureSamplerOps::compare<Float4>(*this, m_magLinear, u, v, ref);
        case Kind::kFloat1: return TextureSamplerOps::compare<Float1>(*this, m_magLinear, u, v, ref);
        case Kind::kDepth24: return TextureSamplerOps::compare<Depth24>(*this, m_magLinear, u, v, ref);
        case Kind::kDepth16: return TextureSamplerOps::compare<Depth16>(*this, m_magLinear, u, v, ref);
    }
    return 0.0f;
}

void TextureSampler::sampleQuadCompare(const float u[4], const float v[4], const float ref[4], float out[4]) {
    DCHECK(bound());
    // The LOD picks the filter (min or mag, hence PCF or a single compare); the compare itself
    // reads the base level — shadow maps carry no mip chain.
    const bool linear = TextureSamplerOps::plan(*this, TextureSamplerOps::quadLod(*this, u, v)).linear;
    m_taps += 4u * (linear ? 4u : 1u);
    switch (m_kind) {
        case Kind::kArgb8: TextureSamplerOps::compareQuad<Argb8>(*this, linear, u, v, ref, out); break;
        case Kind::kHalf4: TextureSamplerOps::compareQuad<Half4>(*this, linear, u, v, ref, out); break;
        case Kind::kFloat4: TextureSamplerOps::compareQuad<Float4>(*this, linear, u, v, ref, out); break;
        case Kind::kFloat1: TextureSamplerOps::compareQuad<Float1>(*this, linear, u, v, ref, out); break;
        case Kind::kDepth24: TextureSamplerOps::compareQuad<Depth24>(*this, linear, u, v, ref, out); break;
        case Kind::kDepth16: TextureSamplerOps::compareQuad<Depth16>(*this, linear, u, v, ref, out); break;
    }
}

}  // namespace cf::gpu
