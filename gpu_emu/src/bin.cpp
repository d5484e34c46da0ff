#include "bin.h"

namespace cf::gpu::raster {

void binChunk(SetupChunk& chunk, uint32_t tilesX, uint32_t tiles) {
    std::vector<uint32_t>& first = chunk.binStart;
    first.assign(size_t{tiles} + 1, 0);
    for (const Triangle& t : chunk.tris)
        for (uint32_t ty = static_cast<uint32_t>(t.minY) / kTileSize; ty <= static_cast<uint32_t>(t.maxY) / kTileSize; ++ty)
            for (uint32_t tx = static_cast<uint32_t>(t.minX) / kTileSize; tx <= static_cast<uint32_t>(t.maxX) / kTileSize; ++tx)
                ++first[ty * tilesX + tx + 1];
    for (uint32_t i = 0; i < tiles; ++i) first[i + 1] += first[i];
    chunk.binCursor.assign(first.begin(), first.end() - 1);
    chunk.binItems.resize(first[tiles]);
    for (uint32_t i = 0; i < chunk.tris.size(); ++i) {
        const Triangle& t = chunk.tris[i];
        for (uint32_t ty = static_cast<uint32_t>(t.minY) / kTileSize; ty <= static_cast<uint32_t>(t.maxY) / kTileSize; ++ty)
            for (uint32_t tx = static_cast<uint32_t>(t.minX) / kTileSize; tx <= static_cast<uint32_t>(t.maxX) / kTileSize; ++tx)
                chunk.binItems[chunk.binCursor[ty * tilesX + tx]++] = i;
    }
}

void tilesWithTriangles(const SetupChunk* chunks, size_t count, uint32_t tiles, std::vector<uint32_t>& out) {
    out.clear();
    for (uint32_t i = 0; i < tiles; ++i) {
        for (size_t c = 0; c < count; ++c) {
            if (chunks[c].binStart[i + 1] != chunks[c].binStart[i]) {
                out.push_back(i);
                break;
            }
        }
    }
}

void binRuns(const SetupChunk* chunks, size_t count, uint32_t tile, std::vector<BinRun>& out) {
    out.clear();
    for (size_t c = 0; c < count; ++c) {
        const SetupChunk& chunk = chunks[c];
        const uint32_t b = chunk.binStart[tile], e = chunk.binStart[tile + 1];
        if (b != e) out.push_back({chunk.tris.data(), chunk.planes.data(), chunk.binItems.data() + b, chunk.binItems.data() + e});
    }
}

}  // namespace cf::gpu::raster
