// Binning (llvmpipe's lp_scene bins): a draw's triangles sorted into the 64×64-pixel tiles their
// bounds touch. Setup runs in parallel chunks and each chunk bins its own triangles; a tile reads
// the chunks in chunk order, so its triangles come in draw order without merging the chunks.
// Private to gpu_emu/src.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "raster_internal.h"
#include "rasterizer.h"

namespace cf::gpu::raster {

// One chunk of a draw's triangles, set up and binned by one task.
struct SetupChunk {
    std::vector<Triangle> tris;
    std::vector<VaryingPlanes> planes;
    std::vector<uint32_t> binStart;  // per tile, its first entry in binItems (tiles + 1 entries)
    std::vector<uint32_t> binItems;  // indices into tris, grouped by tile, in triangle order
    std::vector<uint32_t> binCursor;
    DrawStats stats;
};

// Counting sort of the chunk's triangles by tile (stable: triangle order within a tile).
void binChunk(SetupChunk& chunk, uint32_t tilesX, uint32_t tiles);
// The tiles some chunk has a triangle in, in tile order.
void tilesWithTriangles(const SetupChunk* chunks, size_t count, uint32_t tiles, std::vector<uint32_t>& out);
// A tile's triangles: one run per chunk that has any, in chunk order.
void binRuns(const SetupChunk* chunks, size_t count, uint32_t tile, std::vector<BinRun>& out);

}  // namespace cf::gpu::raster
