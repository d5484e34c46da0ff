// What setup hands to the tile rasterizer (raster_tile.cpp). Private to gpu_emu/src.
//
// The tile rasterizer visits a tile's triangles in bin order; every specialisation of its chain
// evaluates each value with the same operations in the same order per pixel and per sample, so
// they write the same bits (a SIMD stage only computes several pixels or samples at once);
// tests/gpu_emu and the 1-vs-many thread test hold them to that.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "draw_state.h"
#include "gpu_emu/programs.h"
#include "rasterizer.h"

namespace cf::gpu::raster {

constexpr int kSubPixelBits = 8;  // setup precision: 1/256 pixel
constexpr int64_t kOne = int64_t{1} << kSubPixelBits;
constexpr uint32_t kTileSize = 64;
constexpr uint32_t kDepthMax = 0xFFFFFF;

// Sample positions in 1/256 pixel, in storage order (docs/GPU_EMU.md "MSAA").
struct SamplePattern {
    uint32_t count;
    int32_t x[4], y[4];
    uint32_t sx[4], sy[4];  // position in the super-sampled layout
};
inline constexpr SamplePattern kPattern1{1, {128}, {128}, {0}, {0}};
inline constexpr SamplePattern kPattern2{2, {64, 192}, {64, 192}, {0, 1}, {0, 0}};
inline constexpr SamplePattern kPattern4{4, {64, 192, 64, 192}, {64, 64, 192, 192}, {0, 1, 0, 1}, {0, 0, 1, 1}};

inline const SamplePattern& patternFor(uint32_t samples) {
    return samples == 4 ? kPattern4 : samples == 2 ? kPattern2 : kPattern1;
}

struct Plane {
    float a0, ax, ay;  // value at the origin (window 0, 0), d/dx, d/dy
    float at(float x, float y) const { return a0 + ax * x + ay * y; }
};

// The four components of one varying (attribute / w), as four planes in SoA form: the SIMD path
// loads them as vectors.
struct VaryingPlanes {
    float a0[4], ax[4], ay[4];
    float at(int c, float x, float y) const { return a0[c] + ax[c] * x + ay[c] * y; }
};

struct Triangle {
    int64_t A[3], B[3], C[3];  // edge i: A·x + B·y + C ≥ 0 inside (fixed point, bias applied)
    int32_t minX, minY, maxX, maxY;  // pixel bounds, inclusive, clipped to the scissor
    bool front;
    Plane z, invW;
    uint32_t planes;  // first of `varyings` VaryingPlanes in the draw's plane arena
};

// A tile's triangles, in draw order: for each setup chunk (in chunk order), the indices of its
// triangles that touch the tile (in triangle order).
struct BinRun {
    const Triangle* tris;
    const VaryingPlanes* planes;
    const uint32_t* begin;
    const uint32_t* end;
};

// Calls fn(triangle, its chunk's varying planes) for every triangle of a tile, in draw order.
template <typename Fn>
inline void forEachTriangle(const BinRun* runs, size_t count, Fn&& fn) {
    for (size_t r = 0; r < count; ++r)
        for (const uint32_t* it = runs[r].begin; it != runs[r].end; ++it) fn(runs[r].tris[*it], runs[r].planes);
}

struct Target {
    uint8_t* base = nullptr;
    uint32_t pitch = 0;
    bool enabled = false;
    bool blend = false;
    uint32_t mask = 0;  // bit 0 R, 1 G, 2 B, 3 A
};

enum class BlendMode : uint8_t { kGeneric, kAdditive, kAlpha };

}  // namespace cf::gpu::raster
namespace cf::gpu::zcull {
struct DrawPlan;
}
namespace cf::gpu::raster {

struct RasterContext {
    const DrawState* s;
    const zcull::DrawPlan* zcull = nullptr;  // null: no ZCULL for the draw
    BlendMode blendMode = BlendMode::kGeneric;
    const SamplePattern* pattern;
    const FragmentProgram* program;  // null: the null program
    const float* fpConstants;
    uint32_t fpConstantCount;
    uint32_t varyings;
    uint32_t colorFormat, colorBytes;
    std::array<Target, 4> targets;
    uint8_t* zeta = nullptr;
    uint32_t zetaPitch = 0;
    bool earlyZ;
    uint32_t dbMin, dbMax;  // depth bounds as 24-bit integers
    float blendConstant[4];
    // The last pixel column and row inside the surfaces' memory (clip origin + size − 1): the
    // SIMD path reads and rewrites whole quads only inside it.
    int32_t surfaceMaxX = 0, surfaceMaxY = 0;
};

inline float unorm8(uint32_t v) { return static_cast<float>(v & 0xFF) * (1.0f / 255.0f); }
inline uint32_t toUnorm8(float f) {
    f = f > 0.0f ? (f < 1.0f ? f : 1.0f) : 0.0f;  // also maps NaN to 0
    return static_cast<uint32_t>(f * 255.0f + 0.5f);
}
inline uint32_t packArgb8(const float c[4]) {
    return (toUnorm8(c[3]) << 24) | (toUnorm8(c[0]) << 16) | (toUnorm8(c[1]) << 8) | toUnorm8(c[2]);
}
inline uint32_t depth24(double z) { return static_cast<uint32_t>(z * kDepthMax + 0.5); }

// Bits set in a sample mask: SWAR, since without -mpopcnt (not in the x86-64 baseline)
// std::popcount is a libgcc call.
inline uint32_t popcount32(uint32_t x) {
    x = x - ((x >> 1) & 0x55555555u);
    x = (x & 0x33333333u) + ((x >> 2) & 0x33333333u);
    x = (x + (x >> 4)) & 0x0F0F0F0Fu;
    return (x * 0x01010101u) >> 24;
}

// A depth or stencil CompareFunc as a truth table: bit 0 passes a < b, bit 1 a == b, bit 2
// a > b (the GL values 0x200..0x207 are exactly that plus 0x200); anything else is ALWAYS.
inline uint32_t compareTable(uint32_t func) { return func >= 0x200 && func <= 0x207 ? func & 7u : 7u; }

// The tile rasterizer (raster_tile.cpp): coverage, ZCULL, the depth/stencil stage
// (fragment_ops.h), the fragment program and the ROP (rop.h) on a tile's triangles in draw order —
// one per-quad chain, specialised by template flags for what the draw needs. The SIMD ROP for
// 8-bit targets applies without blending or with the additive / alpha blends (any channel mask);
// other blends and FP16 / FP32 / X32 targets go sample by sample through rop.h. `generalOnly`
// runs the least specialised chain (every stage sample by sample): a test hook, same bits.
// One build of it per instruction set, picked at run time (RsxConfig::rasterIsa).
bool simdRopApplies(const RasterContext& rc);
using RasterTileFn = void (*)(const RasterContext& rc, bool generalOnly, const BinRun* runs, size_t runCount, uint32_t tileX,
                              uint32_t tileY, QuadTextures& textures, DrawStats& stats);
namespace sse2 {
void rasterTile(const RasterContext& rc, bool generalOnly, const BinRun* runs, size_t runCount, uint32_t tileX, uint32_t tileY,
                QuadTextures& textures, DrawStats& stats);
}
namespace avx2 {
void rasterTile(const RasterContext& rc, bool generalOnly, const BinRun* runs, size_t runCount, uint32_t tileX, uint32_t tileY,
                QuadTextures& textures, DrawStats& stats);
}

}  // namespace cf::gpu::raster
