// The tile rasterizer: the one per-quad chain — coverage of every sample from the three edge
// functions, ZCULL, the depth clip, depth bounds, stencil and depth, the fragment program, the
// ROP — specialised by template flags for what a draw needs (raster_internal.h says which). The
// least specialised form runs every stage sample by sample (fragment_ops.h, rop.h); the others
// run steps on vectors of samples or pixels, with the same operations in the same order:
//   - a quad's samples are kept in memory order (sample rows of the super-sampled surface, left
//     to right): 4 per int32 vector, 2 per int64 / double vector; so a vector of depths or
//     colours is loaded, compared and stored as the surface holds it;
//   - edge functions are 64-bit (paddq), the sign bits collected with movmskpd, or 32-bit when
//     the triangle's values over the visited quads fit;
//   - depth is evaluated in double (the row start, then one addition of the quad step per quad),
//     converted with cvttpd2dq;
//   - depth bounds compare a sample row of stored depths at once; with stencil (or depth bounds)
//     the stencil and depth tests run sample by sample through fragment_ops' depthStencil;
//     without, the depth test is a compare truth table on a row;
//   - ZCULL's rejected blocks (zcull.h) clear their quads' coverage before any per-sample work;
//   - the program's inputs are the planes evaluated on the quad's four pixels at once (the
//     same multiplications and additions per pixel, so the same bits);
//   - the SIMD ROP packs four pixels per vector, expands them to their samples and writes a
//     sample row with one store, merging uncovered samples (and masked channels) from memory.
// A quad is read and rewritten as whole sample rows only when it lies inside the surface memory
// (the tile owns all of it); the rare quads on the surface's last column or row go sample by
// sample.
#include "raster_internal.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "cmdbuf/method.h"
#include "fragment_ops.h"
#include "rop.h"
#include "zcull.h"

#include <emmintrin.h>  // SSE2: the x86-64 baseline
#include <immintrin.h>  // AVX2, for the AVX2 build's own code

// The file is compiled once per instruction set (raster_tile_avx2.cpp includes it with
// CF_RASTER_ISA = avx2); rasterizer.cpp picks one at run time. The AVX2 build's own code is
// compiled for AVX2 by a target pragma *after* the headers, so the inline functions the headers
// define (one definition the linker may pick from either file) stay baseline code. Every build
// runs the same operations in the same order (no FMA: -ffp-contract=off, and no FMA target), so
// all write the same bits; tests/gpu_emu renders with each forced.
#ifndef CF_RASTER_ISA
#define CF_RASTER_ISA sse2
#define CF_RASTER_BASELINE 1
#else
#pragma GCC target("avx2")
#define CF_RASTER_AVX2 1  // this build's own 8-wide kernels (same lanes, same operations)
#endif

namespace cf::gpu::raster {

namespace g = cmdbuf::gcm;

#ifdef CF_RASTER_BASELINE
bool simdRopApplies(const RasterContext& rc) {
    if (!rc.program) return true;
    const bool eightBit = rc.colorFormat == g::SurfaceColorFormat::A8R8G8B8 ||
                          rc.colorFormat == g::SurfaceColorFormat::X8R8G8B8_Z8R8G8B8 ||
                          rc.colorFormat == g::SurfaceColorFormat::X8R8G8B8_O8R8G8B8;
    for (const Target& t : rc.targets) {
        if (!t.enabled || !t.mask) continue;
        if (!eightBit) return false;
        if (t.blend && rc.blendMode == BlendMode::kGeneric) return false;
    }
    return true;
}
#endif

namespace CF_RASTER_ISA {
namespace {

// The sample layout of a quad with S samples per pixel.
template <uint32_t S>
struct Layout {
    static constexpr uint32_t kSX = S >= 2 ? 2 : 1, kSY = S == 4 ? 2 : 1;  // samples per pixel across, down
    static constexpr uint32_t kCols = 2 * kSX;                            // samples in a sample row of the quad
    static constexpr uint32_t kSlots = 4 * S;
    static constexpr uint32_t kPairs = kSlots / 2;  // int64 / double vectors
    static constexpr uint32_t kVecs = kSlots / 4;   // int32 / float vectors
    static constexpr uint32_t kFull = (1u << kSlots) - 1;

    static constexpr uint32_t row(uint32_t slot) { return slot / kCols; }
    static constexpr uint32_t col(uint32_t slot) { return slot % kCols; }
    static constexpr uint32_t pixel(uint32_t slot) { return (row(slot) / kSY) * 2 + col(slot) / kSX; }
    static constexpr uint32_t sample(uint32_t slot) { return (row(slot) % kSY) * kSX + col(slot) % kSX; }
    static constexpr uint32_t pixelSlots(uint32_t p) {
        uint32_t m = 0;
        for (uint32_t s = 0; s < kSlots; ++s)
            if (pixel(s) == p) m |= 1u << s;
        return m;
    }
    // The slots of the pixels in a 4-bit pixel mask, and the pixels with a slot in a slot mask.
    static constexpr uint32_t slotsOf(uint32_t pixels) {
        uint32_t m = 0;
        for (uint32_t p = 0; p < 4; ++p)
            if (pixels & (1u << p)) m |= pixelSlots(p);
        return m;
    }
    static uint32_t pixelsOf(uint32_t slots) {
        if constexpr (S == 1) {
            return slots;
        } else if constexpr (S == 2) {  // slots p0 p0 p1 p1 | p2 p2 p3 p3
            const uint32_t t = slots | (slots >> 1);
            return (t & 1u) | ((t >> 1) & 2u) | ((t >> 2) & 4u) | ((t >> 3) & 8u);
        } else {  // sample rows of p0 p0 p1 p1: rows 0-1 pixels 0-1, rows 2-3 pixels 2-3
            const uint32_t t = slots | (slots >> 4);          // rows 0|1 in bits 0-3, rows 2|3 in bits 8-11
            const uint32_t u = (t & 0x0F0Fu) | ((t & 0x0F0Fu) >> 1);
            return (u & 1u) | ((u >> 1) & 2u) | ((u >> 6) & 4u) | ((u >> 7) & 8u);
        }
    }
    // Byte offset of a slot from the quad's origin in a surface with `pitch` and 4-byte samples.
    static size_t offset(uint32_t slot, size_t pitch) { return row(slot) * pitch + col(slot) * 4; }
};

// Lane masks for 4-bit sample masks.
alignas(16) constexpr uint32_t kLaneMask[16][4] = {
    {0, 0, 0, 0},       {~0u, 0, 0, 0},     {0, ~0u, 0, 0},     {~0u, ~0u, 0, 0},   {0, 0, ~0u, 0},     {~0u, 0, ~0u, 0},
    {0, ~0u, ~0u, 0},   {~0u, ~0u, ~0u, 0}, {0, 0, 0, ~0u},     {~0u, 0, 0, ~0u},   {0, ~0u, 0, ~0u},   {~0u, ~0u, 0, ~0u},
    {0, 0, ~0u, ~0u},   {~0u, 0, ~0u, ~0u}, {0, ~0u, ~0u, ~0u}, {~0u, ~0u, ~0u, ~0u}};
inline __m128i laneMask(uint32_t bits) { return _mm_load_si128(reinterpret_cast<const __m128i*>(kLaneMask[bits & 15])); }

// Vector j of a quad's samples (4 × 32 bits): for one sample per pixel the quad's two rows of two,
// otherwise sample row j.
template <uint32_t S>
inline __m128i loadSamples(const uint8_t* origin, size_t pitch, uint32_t j) {
    if constexpr (S == 1) {
        const __m128i lo = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(origin));
        const __m128i hi = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(origin + pitch));
        return _mm_unpacklo_epi64(lo, hi);
    } else {
        return _mm_loadu_si128(reinterpret_cast<const __m128i*>(origin + j * pitch));
    }
}
template <uint32_t S>
inline void storeSamples(uint8_t* origin, size_t pitch, uint32_t j, __m128i v, uint32_t bits) {
    if constexpr (S == 1) {
        if (bits & 3) _mm_storel_epi64(reinterpret_cast<__m128i*>(origin), v);
        if (bits & 12) _mm_storel_epi64(reinterpret_cast<__m128i*>(origin + pitch), _mm_unpackhi_epi64(v, v));
    } else {
        _mm_storeu_si128(reinterpret_cast<__m128i*>(origin + j * pitch), v);
    }
}

// Per-pixel values (pixels 0..3 of a quad) spread to vector j of the quad's samples.
template <uint32_t S>
inline __m128i spread(__m128i perPixel, uint32_t j) {
    if constexpr (S == 1) return perPixel;
    else if constexpr (S == 2) return j == 0 ? _mm_unpacklo_epi32(perPixel, perPixel) : _mm_unpackhi_epi32(perPixel, perPixel);
    else return j < 2 ? _mm_unpacklo_epi32(perPixel, perPixel) : _mm_unpackhi_epi32(perPixel, perPixel);
}
template <uint32_t S>
inline __m128 spread(__m128 perPixel, uint32_t j) {
    return _mm_castsi128_ps(spread<S>(_mm_castps_si128(perPixel), j));
}

// toUnorm8 on four values: f > 0 ? min(f, 1) : 0 (NaN → 0), then f · 255 + 0.5 truncated.
inline __m128i toUnorm8x4(__m128 f) {
    // maxps returns its second operand when the first is NaN or both are zero: NaN and −0 → +0.
    const __m128 c = _mm_min_ps(_mm_max_ps(f, _mm_setzero_ps()), _mm_set1_ps(1.0f));
    return _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(c, _mm_set1_ps(255.0f)), _mm_set1_ps(0.5f)));
}
inline __m128i packArgb8x4(__m128 r, __m128 g, __m128 b, __m128 a) {
    return _mm_or_si128(_mm_or_si128(_mm_slli_epi32(toUnorm8x4(a), 24), _mm_slli_epi32(toUnorm8x4(r), 16)),
                        _mm_or_si128(_mm_slli_epi32(toUnorm8x4(g), 8), toUnorm8x4(b)));
}
inline __m128 unorm8x4(__m128i v, int shift) {
    const __m128i c = _mm_and_si128(_mm_srli_epi32(v, shift), _mm_set1_epi32(0xFF));
    return _mm_mul_ps(_mm_cvtepi32_ps(c), _mm_set1_ps(1.0f / 255.0f));
}

// (a0 + ax·x) + ay·y on four pixels: Plane::at's operations.
inline __m128 planeAt(__m128 a0, __m128 ax, __m128 ay, __m128 x, __m128 y) {
    return _mm_add_ps(_mm_add_ps(a0, _mm_mul_ps(ax, x)), _mm_mul_ps(ay, y));
}

uint32_t channelBytes(uint32_t mask) {  // bit 0 R, 1 G, 2 B, 3 A → bytes of 0xAARRGGBB
    return ((mask & 1u) ? 0x00FF0000u : 0u) | ((mask & 2u) ? 0x0000FF00u : 0u) | ((mask & 4u) ? 0x000000FFu : 0u) |
           ((mask & 8u) ? 0xFF000000u : 0u);
}

struct TargetPlan {
    uint32_t index;  // colour target 0..3
    uint32_t mask;   // bit 0 R, 1 G, 2 B, 3 A
    uint8_t* base;
    uint32_t pitch;
    bool blend;
    uint32_t bytes;  // channel mask as bytes of 0xAARRGGBB
};

// Which depth/stencil stage a draw needs: none, the SIMD depth test alone, or the general one
// (depth bounds, two-sided stencil and depth through fragment_ops).
enum class ZMode { kNone, kDepth, kGeneral };

// kGenericRop: every sample through rop.h's ropSample (any format and blend); otherwise 8-bit
// targets four pixels at a time.
template <uint32_t S, ZMode kZ, bool kProgram, bool kKill, bool kGenericRop>
void tile(const RasterContext& rc, const BinRun* runs, size_t runCount, uint32_t tileX, uint32_t tileY, QuadTextures& textures,
          DrawStats& st) {
    using L = Layout<S>;
    const DrawState& s = *rc.s;
    const SamplePattern& pat = *rc.pattern;
    const int32_t tx0 = static_cast<int32_t>(tileX * kTileSize), ty0 = static_cast<int32_t>(tileY * kTileSize);
    const int32_t tx1 = tx0 + static_cast<int32_t>(kTileSize) - 1, ty1 = ty0 + static_cast<int32_t>(kTileSize) - 1;
    const size_t zPitch = rc.zetaPitch;
    const uint32_t table = compareTable(s.depthFunc);
    const __m128i t0 = _mm_set1_epi32((table & 1) ? -1 : 0), t1 = _mm_set1_epi32((table & 2) ? -1 : 0),
                  t2 = _mm_set1_epi32((table & 4) ? -1 : 0);
    const bool depthWrite = s.depthWrite;
    constexpr bool kDepth = kZ != ZMode::kNone;
    const bool boundsTest = kZ == ZMode::kGeneral && s.depthBounds;
    const __m128i dbMinV = _mm_set1_epi32(static_cast<int32_t>(rc.dbMin)), dbMaxV = _mm_set1_epi32(static_cast<int32_t>(rc.dbMax));
    const zcull::DrawPlan* zc = rc.zcull;
    const bool zcullReject = zc && zc->reject, zcullTrack = zc && zc->writesZeta;
    uint64_t dirty = 0, zcullRejected = 0, rejectedBounds = 0;
    const zcull::TileView zview = zcullReject ? zcull::tileView(*zc, tileX, tileY) : zcull::TileView{};

    // Sample offsets from the quad origin (1/256 px) in slot order.
    int64_t sdx[L::kSlots], sdy[L::kSlots];
    for (uint32_t k = 0; k < L::kSlots; ++k) {
        const uint32_t p = L::pixel(k), si = L::sample(k);
        sdx[k] = int64_t{p & 1} * kOne + pat.x[si];
        sdy[k] = int64_t{p >> 1} * kOne + pat.y[si];
    }
    uint32_t slotsOfPixels[16];
    for (uint32_t m = 0; m < 16; ++m) slotsOfPixels[m] = L::slotsOf(m);

    TargetPlan targets[4];
    uint32_t targetCount = 0;
    if constexpr (kProgram) {
        for (uint32_t i = 0; i < 4; ++i) {
            const Target& t = rc.targets[i];
            if (!t.enabled || !t.mask) continue;
            targets[targetCount++] = {i, t.mask, t.base, t.pitch, t.blend, channelBytes(t.mask)};
        }
    }
    const BlendMode blendMode = rc.blendMode;

    FragmentQuad q;
    q.textures = &textures;
    q.constants = rc.fpConstants;
    q.constantCount = rc.fpConstantCount;
    const uint32_t varyings = rc.varyings;
    uint64_t tested = 0, passedCount = 0, ropWrites = 0, rejectedDepth = 0, depthWrites = 0, rejectedKill = 0, shaded = 0;
    const __m128i pixelX = _mm_setr_epi32(0, 1, 0, 1), pixelY = _mm_setr_epi32(0, 0, 1, 1);
    const __m128 half = _mm_set1_ps(0.5f);

    forEachTriangle(runs, runCount, [&](const Triangle& t, const VaryingPlanes* triPlanes) {
        const int32_t x0 = std::max(t.minX, tx0) & ~1, y0 = std::max(t.minY, ty0) & ~1;
        const int32_t x1 = std::min(t.maxX, tx1), y1 = std::min(t.maxY, ty1);
        if (x0 > x1 || y0 > y1) return;
        const uint64_t rejected = zcullReject ? zcull::rejectedBlocks(*zc, zview, t, x0, y0, x1, y1, tileX, tileY, st) : 0;
        const uint32_t quadsX = static_cast<uint32_t>(x1 - x0) / 2 + 1;  // ≤ 32
        int64_t off[3][L::kSlots];  // each edge at each sample slot, relative to the quad origin
        for (uint32_t k = 0; k < L::kSlots; ++k)
            for (int e = 0; e < 3; ++e) off[e][k] = t.A[e] * sdx[k] + t.B[e] * sdy[k];
        __m128d dz[L::kPairs];
        for (uint32_t m = 0; m < L::kPairs; ++m) {
            auto dzOf = [&](uint32_t k) {
                return static_cast<double>(t.z.ax) * (static_cast<double>(sdx[k]) / 256.0) +
                       static_cast<double>(t.z.ay) * (static_cast<double>(sdy[k]) / 256.0);
            };
            dz[m] = _mm_set_pd(dzOf(2 * m + 1), dzOf(2 * m));
        }
        const int64_t stepX[3] = {t.A[0] * 2 * kOne, t.A[1] * 2 * kOne, t.A[2] * 2 * kOne};
        // Small triangles (all of them in the G-buffer) have edge values that fit in 32 bits over
        // the quads visited: then the coverage test runs four samples per vector. An edge is
        // linear, so its extremes over the visited rectangle are at the corners.
        bool narrow = true;
        {
            const int64_t cx[2] = {int64_t{x0} * kOne, int64_t{x1 + 2} * kOne}, cy[2] = {int64_t{y0} * kOne, int64_t{y1 + 2} * kOne};
            constexpr int64_t kLimit = int64_t{1} << 30;
            for (int e = 0; e < 3; ++e)
                for (int c = 0; c < 4; ++c) {
                    const int64_t v = t.A[e] * cx[c & 1] + t.B[e] * cy[c >> 1] + t.C[e];
                    narrow &= v > -kLimit && v < kLimit;
                }
        }
        __m128i o32[3][L::kVecs], o64[3][L::kPairs];
        for (int e = 0; e < 3; ++e) {
            for (uint32_t j = 0; j < L::kVecs; ++j)
                o32[e][j] = _mm_setr_epi32(static_cast<int32_t>(off[e][4 * j]), static_cast<int32_t>(off[e][4 * j + 1]),
                                           static_cast<int32_t>(off[e][4 * j + 2]), static_cast<int32_t>(off[e][4 * j + 3]));
            for (uint32_t m = 0; m < L::kPairs; ++m) o64[e][m] = _mm_set_epi64x(off[e][2 * m + 1], off[e][2 * m]);
        }
        const double zStepX = 2.0 * t.z.ax;
        const VaryingPlanes* vp = triPlanes + t.planes;
        bool planesReady = false;
        // The planes broadcast to four lanes, made when the triangle's first quad is shaded.
        __m128 pa0[kMaxVaryings][4], pax[kMaxVaryings][4], pay[kMaxVaryings][4];
        const __m128 za0 = _mm_set1_ps(t.z.a0), zax = _mm_set1_ps(t.z.ax), zay = _mm_set1_ps(t.z.ay);
        const __m128 wa0 = _mm_set1_ps(t.invW.a0), wax = _mm_set1_ps(t.invW.ax), way = _mm_set1_ps(t.invW.ay);

        for (int32_t qy = y0; qy <= y1; qy += 2) {
            const int64_t ox = int64_t{x0} * kOne, oy = int64_t{qy} * kOne;
            int64_t e[3];
            for (int k = 0; k < 3; ++k) e[k] = t.A[k] * ox + t.B[k] * oy + t.C[k];
            double zRow = static_cast<double>(t.z.a0) + static_cast<double>(t.z.ax) * x0 + static_cast<double>(t.z.ay) * qy;
            // Pixels outside the triangle's (scissored) bounds are not covered: rows qy, qy + 1 and
            // columns qx, qx + 1 as pixel-mask bits (qx ≥ minX − 1 and qx ≤ maxX hold, likewise qy).
            const uint32_t rowPixels = (qy >= t.minY ? 3u : 0u) | (qy + 1 <= t.maxY ? 12u : 0u);
            const bool rowInside = qy + 1 <= rc.surfaceMaxY;
            // Pass 1, without branches on coverage: every quad's sample mask and depth origin (the
            // depth advances by one addition per quad, as the general path's does).
            uint32_t cov[kTileSize / 2];
            double zqs[kTileSize / 2];
            uint32_t nonEmpty = 0;
            if (narrow) {
                __m128i E[3], step[3];
                for (int k = 0; k < 3; ++k) {
                    E[k] = _mm_set1_epi32(static_cast<int32_t>(e[k]));
                    step[k] = _mm_set1_epi32(static_cast<int32_t>(stepX[k]));
                }
#if defined(CF_RASTER_AVX2)
                if constexpr (L::kVecs >= 2) {  // a quad's samples eight per vector
                    __m256i O[3][L::kVecs / 2];
                    for (int k = 0; k < 3; ++k)
                        for (uint32_t v = 0; v < L::kVecs / 2; ++v) O[k][v] = _mm256_set_m128i(o32[k][2 * v + 1], o32[k][2 * v]);
                    __m256i E8[3];
                    const __m256i step8[3] = {_mm256_set1_epi32(static_cast<int32_t>(stepX[0])), _mm256_set1_epi32(static_cast<int32_t>(stepX[1])),
                                              _mm256_set1_epi32(static_cast<int32_t>(stepX[2]))};
                    for (int k = 0; k < 3; ++k) E8[k] = _mm256_set1_epi32(static_cast<int32_t>(e[k]));
                    for (uint32_t j = 0; j < quadsX; ++j) {
                        uint32_t outside = 0;
                        for (uint32_t v = 0; v < L::kVecs / 2; ++v) {
                            const __m256i sum = _mm256_or_si256(_mm256_or_si256(_mm256_add_epi32(E8[0], O[0][v]), _mm256_add_epi32(E8[1], O[1][v])),
                                                                _mm256_add_epi32(E8[2], O[2][v]));
                            outside |= static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(sum))) << (8 * v);
                        }
                        for (int k = 0; k < 3; ++k) E8[k] = _mm256_add_epi32(E8[k], step8[k]);
                        cov[j] = ~outside & L::kFull;
                        zqs[j] = zRow;
                        zRow += zStepX;
                    }
                } else
#endif
                for (uint32_t j = 0; j < quadsX; ++j) {
                    uint32_t outside = 0;
                    for (uint32_t v = 0; v < L::kVecs; ++v) {
                        const __m128i sum = _mm_or_si128(_mm_or_si128(_mm_add_epi32(E[0], o32[0][v]), _mm_add_epi32(E[1], o32[1][v])),
                                                         _mm_add_epi32(E[2], o32[2][v]));
                        outside |= static_cast<uint32_t>(_mm_movemask_ps(_mm_castsi128_ps(sum))) << (4 * v);
                    }
                    for (int k = 0; k < 3; ++k) E[k] = _mm_add_epi32(E[k], step[k]);
                    cov[j] = ~outside & L::kFull;
                    zqs[j] = zRow;
                    zRow += zStepX;
                }
            } else {
                for (uint32_t j = 0; j < quadsX; ++j) {
                    const __m128i E0 = _mm_set1_epi64x(e[0]), E1 = _mm_set1_epi64x(e[1]), E2 = _mm_set1_epi64x(e[2]);
                    uint32_t outside = 0;
                    for (uint32_t m = 0; m < L::kPairs; ++m) {
                        const __m128i v = _mm_or_si128(_mm_or_si128(_mm_add_epi64(E0, o64[0][m]), _mm_add_epi64(E1, o64[1][m])),
                                                       _mm_add_epi64(E2, o64[2][m]));
                        outside |= static_cast<uint32_t>(_mm_movemask_pd(_mm_castsi128_pd(v))) << (2 * m);
                    }
                    for (int k = 0; k < 3; ++k) e[k] += stepX[k];
                    cov[j] = ~outside & L::kFull;
                    zqs[j] = zRow;
                    zRow += zStepX;
                }
            }
            // Only the first and the last quad of a row can reach outside the bounds.
            cov[0] &= slotsOfPixels[rowPixels & ((x0 >= t.minX ? 5u : 0u) | 10u)];
            {
                const int32_t qx = x0 + 2 * static_cast<int32_t>(quadsX - 1);
                cov[quadsX - 1] &= slotsOfPixels[rowPixels & (5u | (qx + 1 <= t.maxX ? 10u : 0u))];
            }
            if (rowPixels != 15)
                for (uint32_t j = 1; j + 1 < quadsX; ++j) cov[j] &= slotsOfPixels[rowPixels];
            // ZCULL: the quads of rejected blocks do no per-sample work.
            if (const uint32_t rowRejected = static_cast<uint32_t>(rejected >> ((static_cast<uint32_t>(qy - ty0) / zcull::kBlockSize) * zcull::kBlocksPerTileRow)) & 0xFFu) {
                for (uint32_t j = 0; j < quadsX; ++j) {
                    const uint32_t bx = static_cast<uint32_t>(x0 + 2 * static_cast<int32_t>(j) - tx0) / zcull::kBlockSize;
                    if ((rowRejected >> bx) & 1u) {
                        zcullRejected += popcount32(cov[j]);
                        cov[j] = 0;
                    }
                }
            }
            for (uint32_t j = 0; j < quadsX; ++j) nonEmpty |= (cov[j] != 0 ? 1u : 0u) << j;

            // Pass 2: the covered quads, left to right.
            for (uint32_t quads = nonEmpty; quads; quads &= quads - 1) {
                const uint32_t qi = static_cast<uint32_t>(std::countr_zero(quads));
                const int32_t qx = x0 + 2 * static_cast<int32_t>(qi);
                const uint32_t cover = cov[qi];
                const double zq = zqs[qi];
                tested += popcount32((cover));
                const bool inside = rowInside && qx + 1 <= rc.surfaceMaxX;

                // The depth clip and the fragment depths (24-bit), per sample.
                uint32_t inRange = 0;
                __m128i depth[L::kVecs];
#if defined(CF_RASTER_AVX2)
                {  // four samples per double vector
                    const __m256d zqv = _mm256_set1_pd(zq), zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
                    const __m256d scale = _mm256_set1_pd(static_cast<double>(kDepthMax)), round = _mm256_set1_pd(0.5);
                    for (uint32_t j = 0; j < L::kVecs; ++j) {
                        const __m256d z = _mm256_add_pd(zqv, _mm256_set_m128d(dz[2 * j + 1], dz[2 * j]));
                        const int m = _mm256_movemask_pd(_mm256_and_pd(_mm256_cmp_pd(z, zero, _CMP_GE_OQ), _mm256_cmp_pd(z, one, _CMP_LE_OQ)));
                        inRange |= static_cast<uint32_t>(m) << (4 * j);
                        depth[j] = _mm256_cvttpd_epi32(_mm256_add_pd(_mm256_mul_pd(z, scale), round));
                    }
                }
                if constexpr (false)
#endif
                {
                    const __m128d zqv = _mm_set1_pd(zq), zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0);
                    const __m128d scale = _mm_set1_pd(static_cast<double>(kDepthMax)), round = _mm_set1_pd(0.5);
                    for (uint32_t j = 0; j < L::kVecs; ++j) {
                        const __m128d za = _mm_add_pd(zqv, dz[2 * j]), zb = _mm_add_pd(zqv, dz[2 * j + 1]);
                        const int ma = _mm_movemask_pd(_mm_and_pd(_mm_cmpge_pd(za, zero), _mm_cmple_pd(za, one)));
                        const int mb = _mm_movemask_pd(_mm_and_pd(_mm_cmpge_pd(zb, zero), _mm_cmple_pd(zb, one)));
                        inRange |= static_cast<uint32_t>(ma | (mb << 2)) << (4 * j);
                        const __m128i da = _mm_cvttpd_epi32(_mm_add_pd(_mm_mul_pd(za, scale), round));
                        const __m128i db = _mm_cvttpd_epi32(_mm_add_pd(_mm_mul_pd(zb, scale), round));
                        depth[j] = _mm_unpacklo_epi64(da, db);
                    }
                }
                uint32_t live = cover & inRange;
                if (!live) continue;

                const size_t zOffset = static_cast<size_t>(qy) * L::kSY * zPitch + static_cast<size_t>(qx) * L::kSX * 4;
                // Depth bounds on the stored depth, before stencil and depth (and before a killing program).
                if (boundsTest) {
                    const uint8_t* zq0 = rc.zeta + zOffset;
                    uint32_t ok = 0;
                    if (inside) {
                        for (uint32_t j = 0; j < L::kVecs; ++j) {
                            const uint32_t bits = (live >> (4 * j)) & 15;
                            if (!bits) continue;
                            const __m128i sd = _mm_srli_epi32(loadSamples<S>(zq0, zPitch, j), 8);
                            const __m128i out = _mm_or_si128(_mm_cmplt_epi32(sd, dbMinV), _mm_cmpgt_epi32(sd, dbMaxV));
                            ok |= (~static_cast<uint32_t>(_mm_movemask_ps(_mm_castsi128_ps(out))) & bits) << (4 * j);
                        }
                    } else {
                        for (uint32_t bit = live; bit; bit &= bit - 1) {
                            const uint32_t k = static_cast<uint32_t>(std::countr_zero(bit));
                            uint32_t stored;
                            std::memcpy(&stored, zq0 + L::offset(k, zPitch), 4);
                            if (depthBoundsPass(rc, stored)) ok |= 1u << k;
                        }
                    }
                    rejectedBounds += popcount32(live) - popcount32(ok);
                    live = ok;
                    if (!live) continue;
                }
                if (zcullTrack) dirty |= zcull::blockBit(qx, qy, tx0, ty0);
                // Depth test (and write) of the samples in `in`; returns those that pass.
                auto depthTest = [&](uint32_t in) -> uint32_t {
                    uint32_t pass = 0;
                    if constexpr (kZ == ZMode::kGeneral) {  // stencil and depth, sample by sample
                        if (!s.depthTest && !s.stencilTest) return in;  // depth bounds alone
                        alignas(16) uint32_t dv[L::kSlots];
                        for (uint32_t j = 0; j < L::kVecs; ++j) _mm_store_si128(reinterpret_cast<__m128i*>(dv + 4 * j), depth[j]);
                        uint8_t* zq0 = rc.zeta + zOffset;
                        for (uint32_t bit = in; bit; bit &= bit - 1) {
                            const uint32_t k = static_cast<uint32_t>(std::countr_zero(bit));
                            if (depthStencil(rc, reinterpret_cast<uint32_t*>(zq0 + L::offset(k, zPitch)), dv[k], t.front, st)) pass |= 1u << k;
                        }
                        return pass;
                    }
                    uint8_t* zq0 = rc.zeta + zOffset;
                    if (inside) {
                        for (uint32_t j = 0; j < L::kVecs; ++j) {
                            const uint32_t bits = (in >> (4 * j)) & 15;
                            if (!bits) continue;
                            const __m128i stored = loadSamples<S>(zq0, zPitch, j);
                            const __m128i sd = _mm_srli_epi32(stored, 8), d = depth[j];
                            const __m128i ok = _mm_and_si128(
                                _mm_or_si128(_mm_or_si128(_mm_and_si128(_mm_cmplt_epi32(d, sd), t0), _mm_and_si128(_mm_cmpeq_epi32(d, sd), t1)),
                                             _mm_and_si128(_mm_cmpgt_epi32(d, sd), t2)),
                                laneMask(bits));
                            const uint32_t okBits = static_cast<uint32_t>(_mm_movemask_ps(_mm_castsi128_ps(ok)));
                            pass |= okBits << (4 * j);
                            if (depthWrite && okBits) {
                                const __m128i nv = _mm_or_si128(_mm_slli_epi32(d, 8), _mm_and_si128(stored, _mm_set1_epi32(0xFF)));
                                storeSamples<S>(zq0, zPitch, j, _mm_or_si128(_mm_and_si128(ok, nv), _mm_andnot_si128(ok, stored)), okBits);
                            }
                        }
                    } else {
                        alignas(16) uint32_t dv[L::kSlots];
                        for (uint32_t j = 0; j < L::kVecs; ++j) _mm_store_si128(reinterpret_cast<__m128i*>(dv + 4 * j), depth[j]);
                        for (uint32_t bit = in; bit; bit &= bit - 1) {
                            const uint32_t k = static_cast<uint32_t>(std::countr_zero(bit));
                            uint8_t* zs = zq0 + L::offset(k, zPitch);
                            uint32_t stored;
                            std::memcpy(&stored, zs, 4);
                            const uint32_t sd = stored >> 8;
                            const uint32_t outcome = (dv[k] >= sd ? 1u : 0u) + (dv[k] > sd ? 1u : 0u);
                            if ((table >> outcome) & 1u) {
                                pass |= 1u << k;
                                if (depthWrite) {
                                    const uint32_t nv = (dv[k] << 8) | (stored & 0xFF);
                                    std::memcpy(zs, &nv, 4);
                                }
                            }
                        }
                    }
                    const uint32_t n = popcount32((pass));
                    rejectedDepth += popcount32((in)) - n;
                    if (depthWrite) depthWrites += n;
                    return pass;
                };

                uint32_t pass = live;
                if constexpr (kDepth && !kKill) {
                    pass = depthTest(live);
                    if (!pass) continue;
                }

                if constexpr (kProgram) {
                    if (!planesReady) {
                        planesReady = true;
                        for (uint32_t k = 0; k < varyings; ++k)
                            for (int c = 0; c < 4; ++c) {
                                pa0[k][c] = _mm_set1_ps(vp[k].a0[c]);
                                pax[k][c] = _mm_set1_ps(vp[k].ax[c]);
                                pay[k][c] = _mm_set1_ps(vp[k].ay[c]);
                            }
                    }
                    q.covered = static_cast<uint8_t>(L::pixelsOf(pass));
                    const __m128 fx = _mm_add_ps(_mm_cvtepi32_ps(_mm_add_epi32(_mm_set1_epi32(qx), pixelX)), half);
                    const __m128 fy = _mm_add_ps(_mm_cvtepi32_ps(_mm_add_epi32(_mm_set1_epi32(qy), pixelY)), half);
                    _mm_storeu_ps(q.x, fx);
                    _mm_storeu_ps(q.y, fy);
                    _mm_storeu_ps(q.z, planeAt(za0, zax, zay, fx, fy));
                    const __m128 w = _mm_div_ps(_mm_set1_ps(1.0f), planeAt(wa0, wax, way, fx, fy));
                    for (uint32_t k = 0; k < varyings; ++k)
                        for (int c = 0; c < 4; ++c)
                            _mm_storeu_ps(q.varyings[k][c], _mm_mul_ps(planeAt(pa0[k][c], pax[k][c], pay[k][c], fx, fy), w));
                    q.frontFacing = t.front;
                    q.kill = 0;
                    rc.program->fn(q);
                    shaded += 4;
                    if constexpr (kKill) {
                        if (q.kill) {
                            const uint32_t killed = slotsOfPixels[q.kill & 15];
                            rejectedKill += popcount32((pass & killed));
                            pass &= ~killed;
                        }
                        if constexpr (kDepth) pass = depthTest(pass);
                    }
                }
                if (!pass) continue;
                passedCount += popcount32((pass));

                if constexpr (kProgram) {
                    for (uint32_t ti2 = 0; ti2 < targetCount; ++ti2) {
                        const TargetPlan& tg = targets[ti2];
                        ropWrites += popcount32((pass));
                        const uint32_t bpp = rc.colorBytes;
                        uint8_t* origin = tg.base + static_cast<size_t>(qy) * L::kSY * tg.pitch + static_cast<size_t>(qx) * L::kSX * bpp;
                        const float(*col)[4] = q.color[tg.index];
                        if (kGenericRop || !inside) {
                            for (uint32_t bit = pass; bit; bit &= bit - 1) {
                                const uint32_t k = static_cast<uint32_t>(std::countr_zero(bit));
                                const uint32_t p = L::pixel(k);
                                const float src[4] = {col[0][p], col[1][p], col[2][p], col[3][p]};
                                ropSample(rc, rc.targets[tg.index], origin + L::row(k) * tg.pitch + L::col(k) * bpp, src);
                            }
                            continue;
                        }
                        const __m128 r = _mm_loadu_ps(col[0]), gg = _mm_loadu_ps(col[1]), b = _mm_loadu_ps(col[2]), a = _mm_loadu_ps(col[3]);
                        const __m128i bytes = _mm_set1_epi32(static_cast<int>(tg.bytes));
                        const bool fullBytes = tg.bytes == 0xFFFFFFFFu;
                        if (!tg.blend) {
                            const __m128i packed = packArgb8x4(r, gg, b, a);
                            for (uint32_t j = 0; j < L::kVecs; ++j) {
                                const uint32_t bits = (pass >> (4 * j)) & 15;
                                if (!bits) continue;
                                __m128i v = spread<S>(packed, j);
                                if (bits != 15 || !fullBytes) {
                                    const __m128i old = loadSamples<S>(origin, tg.pitch, j);
                                    const __m128i m = _mm_and_si128(laneMask(bits), bytes);
                                    v = _mm_or_si128(_mm_and_si128(m, v), _mm_andnot_si128(m, old));
                                }
                                storeSamples<S>(origin, tg.pitch, j, v, bits);
                            }
                        } else {
                            for (uint32_t j = 0; j < L::kVecs; ++j) {
                                const uint32_t bits = (pass >> (4 * j)) & 15;
                                if (!bits) continue;
                                const __m128i old = loadSamples<S>(origin, tg.pitch, j);
                                const __m128 sr = spread<S>(r, j), sg = spread<S>(gg, j), sb = spread<S>(b, j), sa = spread<S>(a, j);
                                const __m128 dr = unorm8x4(old, 16), dg = unorm8x4(old, 8), db = unorm8x4(old, 0), da = unorm8x4(old, 24);
                                __m128i v;
                                if (blendMode == BlendMode::kAdditive) {
                                    v = packArgb8x4(_mm_add_ps(sr, dr), _mm_add_ps(sg, dg), _mm_add_ps(sb, db), _mm_add_ps(sa, da));
                                } else {
                                    const __m128 inv = _mm_sub_ps(_mm_set1_ps(1.0f), sa);
                                    v = packArgb8x4(_mm_add_ps(_mm_mul_ps(sr, sa), _mm_mul_ps(dr, inv)),
                                                  _mm_add_ps(_mm_mul_ps(sg, sa), _mm_mul_ps(dg, inv)),
                                                  _mm_add_ps(_mm_mul_ps(sb, sa), _mm_mul_ps(db, inv)),
                                                  _mm_add_ps(_mm_mul_ps(sa, sa), _mm_mul_ps(da, inv)));
                                }
                                const __m128i m = _mm_and_si128(laneMask(bits), bytes);
                                storeSamples<S>(origin, tg.pitch, j, _mm_or_si128(_mm_and_si128(m, v), _mm_andnot_si128(m, old)), bits);
                            }
                        }
                    }
                }
            }
        }
    });
    st.samplesTested += tested;
    st.samplesPassed += passedCount;
    st.ropWrites += ropWrites;
    st.rejectedDepth += rejectedDepth;
    st.depthWrites += depthWrites;
    st.rejectedKill += rejectedKill;
    st.fragmentsShaded += shaded;
    st.zcullRejected += zcullRejected;
    st.rejectedDepthBounds += rejectedBounds;
    if (dirty) zcull::refreshBlocks(*zc, rc.zeta, tileX, tileY, dirty);
}

template <uint32_t S, ZMode kZ, bool kGenericRop>
void tileForZ(const RasterContext& rc, const BinRun* runs, size_t runCount, uint32_t tileX, uint32_t tileY, QuadTextures& textures,
              DrawStats& st) {
    if (!rc.program) tile<S, kZ, false, false, kGenericRop>(rc, runs, runCount, tileX, tileY, textures, st);
    else if (!rc.earlyZ) tile<S, kZ, true, true, kGenericRop>(rc, runs, runCount, tileX, tileY, textures, st);
    else tile<S, kZ, true, false, kGenericRop>(rc, runs, runCount, tileX, tileY, textures, st);
}

template <uint32_t S>
void tileFor(const RasterContext& rc, bool generalOnly, const BinRun* runs, size_t runCount, uint32_t tileX, uint32_t tileY,
             QuadTextures& textures, DrawStats& st) {
    const DrawState& s = *rc.s;
    const bool zeta = s.depthTest || s.stencilTest || s.depthBounds;
    if (generalOnly || !simdRopApplies(rc)) {  // the least specialised chain: every stage per sample
        if (zeta) tileForZ<S, ZMode::kGeneral, true>(rc, runs, runCount, tileX, tileY, textures, st);
        else tileForZ<S, ZMode::kNone, true>(rc, runs, runCount, tileX, tileY, textures, st);
    } else if (s.stencilTest || s.depthBounds) {
        tileForZ<S, ZMode::kGeneral, false>(rc, runs, runCount, tileX, tileY, textures, st);
    } else if (s.depthTest) {
        tileForZ<S, ZMode::kDepth, false>(rc, runs, runCount, tileX, tileY, textures, st);
    } else {
        tileForZ<S, ZMode::kNone, false>(rc, runs, runCount, tileX, tileY, textures, st);
    }
}

}  // namespace

void rasterTile(const RasterContext& rc, bool generalOnly, const BinRun* runs, size_t runCount, uint32_t tileX, uint32_t tileY,
                QuadTextures& textures, DrawStats& st) {
    switch (rc.pattern->count) {
        case 4: tileFor<4>(rc, generalOnly, runs, runCount, tileX, tileY, textures, st); break;
        case 2: tileFor<2>(rc, generalOnly, runs, runCount, tileX, tileY, textures, st); break;
        default: tileFor<1>(rc, generalOnly, runs, runCount, tileX, tileY, textures, st); break;
    }
}

}  // namespace CF_RASTER_ISA

}  // namespace cf::gpu::raster
