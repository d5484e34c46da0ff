// `cellframe bench raster`: the emulated RSX's rasterizer on the same work as llvmpipe.
//
// The "grid scene" at 1280×720 (60° vertical FOV, 16:9, near 0.5, far 200): layers of screen-
// covering grids at view depth 8 + 1.5·i, each 1.02× the frustum at its depth, cells of
// sqrt(2·16) px (two triangles of ~16 px per cell), displaced in z by
// 0.25·sin(x·6/hw + i)·cos(y·5/hh); indexed u32, vertex = position3 + normal3 + uv2 floats;
// back-face culling; depth LESS with write; a G-buffer program writing 4 RGBA8 targets. The
// clear of the 4 targets + D24S8 is part of every timed frame. Cases and the llvmpipe figures
// measured on this machine (Mesa 22.3.6, 2 threads, median ms) are in kRasterCases.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cf::bench {

struct RasterCase {
    const char* name;
    double llvmpipeMs;  // median, 2 threads, same work
    const char* what;
};

inline constexpr RasterCase kRasterCases[] = {
    {"gbuffer-240k", 67.0, "4 grid layers (~240k triangles) back to front into the 4-target G-buffer"},
    {"gbuffer-240k-f2b", 51.6, "the same, front to back"},
    {"depth-240k", 47.8, "the same, depth only (null program)"},
    {"gbuffer-1m", 279.6, "17 layers (~1M triangles)"},
    {"gbuffer-240k-msaa4", 166.1, "gbuffer-240k at 4x MSAA"},
    {"resolve-msaa4", 21.1, "NV3089 resolve of the four 4x targets"},
    {"sun", 12.2, "full-screen pass: 4 targets + depth, position from depth, GGX, additive"},
    {"sun-pcf12", 31.1, "sun plus 12 hardware-compare taps into a 2048^2 D24 map"},
    {"lights-100", 35.3, "100 point lights as 200-triangle spheres, stencil mark + shade"},
};

struct RasterBenchOptions {
    std::vector<uint32_t> threads{1, 2};
    uint32_t repetitions = 5;
    std::string only;  // run only the case with this name
};

struct RasterResult {
    std::string name;
    uint32_t threads = 0;
    double msMedian = 0, msMin = 0;
    double llvmpipeMs = 0;
    uint64_t triangles = 0, fragmentsShaded = 0, samplesTested = 0;
    double estRsxMs = 0;  // the timing model's estimate of the same frame on the real RSX
};

// Runs every case (or `only`) for each thread count; an unknown case name is an empty result.
std::vector<RasterResult> runRasterBench(const RasterBenchOptions& options);

}  // namespace cf::bench

#include <ostream>

#include "common/error.h"

namespace cf::bench {

// `cellframe bench raster [--json] [--csv FILE] [--reps N] [--threads 1,2] [--case NAME]`.
struct RasterBenchCommand {
    RasterBenchOptions options;
    bool json = false;
    std::string csvPath;
};
// Human output is a table with the llvmpipe column and the ratio; --json prints one object per
// case per line: "name", "threads", "ms_median", "ms_min", "llvmpipe_ms", "ratio", …
cf::Status runRasterBenchCommand(const RasterBenchCommand& command, std::ostream& out);

}  // namespace cf::bench
