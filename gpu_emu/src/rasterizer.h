// The rasterizer: vertex fetch and programs → clipping → fixed-point setup → binning into tiles →
// tiles rasterized in parallel (early tests, fragment programs on quads, ROP).
//
// Split as llvmpipe's setup / bin / raster, with an explicit DrawState snapshot per draw and no
// global state. Tiles cover disjoint pixels and each tile processes its triangles in draw order,
// so the result is bit-identical for any number of raster threads.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "draw_state.h"
#include "gpu_emu/counters.h"
#include "gpu_emu/memory.h"
#include "gpu_emu/programs.h"
#include "tile_pool.h"

namespace cf::gpu {

// What the rasterizer counted for one draw or clear (counters.inc, Draw column).
struct DrawStats {
#define CF_COUNTER_STRUCT DrawStats
#define CF_COUNTER_SELECT(Draw, Observed, Rsx, Pass) CF_COUNTER_IF_##Draw
#include "gpu_emu/counter_struct.inc"
};

namespace zcull {
class Zcull;
}

struct RasterOptions {
    bool zcull = true;         // keep ZCULL memory and reject with it (RsxConfig::zcull)
    bool generalOnly = false;  // every draw on the general per-sample path (RsxConfig::rasterPath)
    bool avx2 = false;         // the tile rasterizer's AVX2 build (the CPU must have AVX2)
};

class Rasterizer {
public:
    Rasterizer(uint32_t threads, const std::string& name, RasterOptions options = {});
    ~Rasterizer();

    uint32_t threads() const { return m_pool.threads(); }

    // Executes one draw. `countSamples` is whether the zpass counter is on (stats.samplesPassed
    // is filled either way). Returns false with `error` for what the RSX cannot execute (memory
    // outside the simulated memory, an unregistered program, an unsupported format).
    bool draw(const DrawState& s, RsxMemory& memory, const ProgramRegistry& programs, DrawStats& stats,
              std::string* error);
    // CLEAR_SURFACE: colour channels, depth and stencil by mask, inside clip ∩ scissor.
    bool clear(const DrawState& s, RsxMemory& memory, DrawStats& stats, std::string* error);
    // INVALIDATE_ZCULL: every block of every surface becomes unknown.
    void invalidateZcull();
    // Something other than a draw's depth/stencil stage wrote [offset, offset + bytes) (a blit):
    // the ZCULL memory of a zeta surface there is forgotten.
    void memoryWritten(Location location, uint32_t offset, uint64_t bytes);

private:
    struct Scratch;  // per-draw buffers reused from draw to draw (rasterizer.cpp)

    TilePool m_pool;
    std::unique_ptr<Scratch> m_scratch;
    RasterOptions m_options;
    std::unique_ptr<zcull::Zcull> m_zcull;
};

}  // namespace cf::gpu
