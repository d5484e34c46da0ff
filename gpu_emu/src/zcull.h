// ZCULL: the RSX's coarse depth/stencil cull memory. Private to gpu_emu/src.
//
// For every 8×8-pixel block of a zeta surface the RSX keeps what it knows of the samples stored
// there — the least and greatest depth, whether every sample holds the same stencil value (and
// which) — and rejects a triangle's block before any per-sample work when no sample of it could
// pass: the depth bounds range misses [z min, z max], the triangle's nearest depth fails the depth
// function against the block, or the stencil function fails for the block's uniform stencil.
//
// The model is conservative by construction, so images are the same bits with ZCULL on or off:
//   - a block is rejected only when every sample the triangle covers in it would fail a test
//     *without side effects* (the stencil op the failure runs leaves the value unchanged);
//   - what a draw writes during the draw is not yet in the blocks, so a draw only uses what its
//     own writes cannot invalidate (a LESS depth write only lowers depths, so z max stays an upper
//     bound; a sample outside the depth bounds is never written; a uniform stencil value counts
//     only if no op of the draw can change it);
//   - after a tile of a draw that writes the zeta buffer, every block it wrote is recomputed
//     exactly from memory; CLEAR_SURFACE sets the blocks it covers; INVALIDATE_ZCULL, blits and
//     colour writes into the zeta range forget them. A block nothing has described is unknown
//     and rejects nothing; so are blocks the surface only partly covers.
// Writes the RSX cannot see (SPU or PPU code storing into a zeta buffer) need INVALIDATE_ZCULL, as
// on the hardware.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "draw_state.h"
#include "gpu_emu/memory.h"
#include "raster_internal.h"

namespace cf::gpu::zcull {

constexpr uint32_t kBlockSize = 8;                                  // pixels
constexpr uint32_t kBlocksPerTileRow = raster::kTileSize / kBlockSize;  // 8: a tile's blocks fit a uint64_t

constexpr uint8_t kDepthKnown = 1;      // zmin / zmax hold every sample's depth
constexpr uint8_t kStencilUniform = 2;  // every sample's stencil is `stencil`

struct Block {
    uint32_t zmin = 0, zmax = 0;  // 24-bit stored depths
    uint8_t stencil = 0;
    uint8_t flags = 0;
};

// The ZCULL memory of one zeta surface (location, offset, pitch, sample layout and extent).
struct Surface {
    Location location = Location::kLocal;
    uint32_t offset = 0, pitch = 0, antialias = 0, width = 0, height = 0;  // width, height: pixels
    uint32_t samplesX = 1, samplesY = 1;
    uint32_t blocksX = 0, blocksY = 0;  // blocks touching the surface
    uint32_t fullX = 0, fullY = 0;      // blocks lying wholly inside it (the only ones ever known)
    std::vector<Block> blocks;

    uint64_t bytes() const { return uint64_t{pitch} * height * samplesY; }
};

enum class DepthReject : uint8_t { kNone, kLess, kLequal, kGreater, kGequal, kEqual, kNever };

// What a draw may reject and must maintain, fixed when the draw starts.
struct DrawPlan {
    Surface* surface = nullptr;
    bool reject = false;      // rejection on (RsxConfig::zcull and SET_ZCULL_EN); blocks are kept either way
    bool writesZeta = false;  // the draw may change stored depth or stencil: refresh what it writes
    bool bounds = false;
    uint32_t dbMin = 0, dbMax = 0;
    DepthReject depth = DepthReject::kNone;
    bool stencilTest = false;
    uint64_t stencilReject[4] = {};  // bit v: stencil v fails for every face, its fail op keeps it
    uint64_t stencilStable[4] = {};  // bit v: no op of the draw changes a sample holding v
    bool depthQuietAll = true;       // any stencil value is left unchanged by a depth failure

    bool any() const { return surface != nullptr; }
};

DrawPlan makePlan(const DrawState& s, Surface* surface, bool reject, uint32_t dbMin, uint32_t dbMax);

// What a tile's blocks hold, summarised once per tile and draw: a triangle whose depth range
// cannot fail against any of them skips the per-block tests.
struct TileView {
    bool anyKnown = false;
    uint32_t minZmax = raster::kDepthMax, maxZmin = 0;  // over the tile's blocks with known depth
};
TileView tileView(const DrawPlan& plan, uint32_t tileX, uint32_t tileY);

// The blocks of tile (tileX, tileY) that ZCULL rejects for triangle `t`, whose pixels in the tile
// are [x0, x1] × [y0, y1]: bit by · 8 + bx for the tile's block (bx, by). Counts the pairs tested
// and rejected.
uint64_t rejectedBlocks(const DrawPlan& plan, const TileView& view, const raster::Triangle& t, int32_t x0, int32_t y0, int32_t x1,
                        int32_t y1, uint32_t tileX, uint32_t tileY, DrawStats& stats);

// Recomputes the tile's blocks in `dirty` exactly from the zeta buffer (after the tile's draw wrote them).
void refreshBlocks(const DrawPlan& plan, const uint8_t* zeta, uint32_t tileX, uint32_t tileY, uint64_t dirty);

// The tile's block of pixel (x, y) as a bit of a tile mask (x, y inside the tile).
inline uint64_t blockBit(int32_t x, int32_t y, int32_t tileX0, int32_t tileY0) {
    return uint64_t{1} << ((static_cast<uint32_t>(y - tileY0) / kBlockSize) * kBlocksPerTileRow +
                           static_cast<uint32_t>(x - tileX0) / kBlockSize);
}

// The ZCULL memories of the zeta surfaces the RSX has drawn to (back end only).
class Zcull {
public:
    // The surface's ZCULL memory, made unknown when it is new (a different surface over the same
    // memory forgets the old one).
    Surface* bind(const SurfaceState& sf);
    // After CLEAR_SURFACE wrote depth and/or stencil over pixels [x0, x1] × [y0, y1].
    void cleared(const SurfaceState& sf, const uint8_t* zeta, int32_t x0, int32_t y0, int32_t x1, int32_t y1, bool depth,
                 uint32_t stencilMask, uint32_t value);
    void invalidateAll();                                                 // INVALIDATE_ZCULL
    void invalidateRange(Location location, uint32_t offset, uint64_t bytes);  // a write into zeta memory

private:
    std::vector<std::unique_ptr<Surface>> m_surfaces;  // most recently bound last
};

}  // namespace cf::gpu::zcull
