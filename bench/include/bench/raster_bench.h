// `cellframe bench raster`: the emulated RSX's rasterizer on the same work as llvmpipe.
//
// The "grid scene" at 1280×720 (60° vertical FOV, 16:9, near 0.5, far 200): layers of screen-
// covering grids at view depth 8 + 1.5·i, each 1.02× the frustum at its depth, cells of
// sqrt(2·16) px (two triangles of ~16 px per cell), displaced in z by
// 0.25·sin(x·6/hw + i)·cos(y·5/hh); indexed u32, vertex = position3 + normal3 + uv2 floats;
// back-face culling; depth LESS with write; a G-buffer program writing 4 RGBA8 targets. The
// clear of the 4 targets + D24S8 is part of every timed frame. Cases and the llvmpipe figures
// measured earlier on this machine (Mesa 22.3.6, 2 threads, median ms) are in kRasterCases;
// `--peer llvmpipe` measures llvmpipe on the same work in the same invocation instead. The
// geometry, lights and constants both sides draw are in bench/raster_scene.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/error.h"

namespace cf::bench {

struct RasterCase {
    const char* name;
    double llvmpipeMs;  // median, 2 threads, same work: the table shown without --peer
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
    uint64_t samplesPassed = 0;  // samples that passed every test (the zpass counter), per frame
    double estRsxMs = 0;  // the timing model's estimate of the same frame on the real RSX
    // The llvmpipe peer at the same thread count in the same invocation (`--peer llvmpipe`).
    bool peerRan = false;
    double peerMsMedian = 0, peerMsMin = 0;
    uint64_t peerTriangles = 0, peerSamplesPassed = 0;  // triangles submitted; GL_SAMPLES_PASSED per frame
};

// Runs every case (or `only`) for each thread count; an unknown case name is an empty result.
// Each case runs one untimed warm-up frame, then `repetitions` timed frames.
std::vector<RasterResult> runRasterBench(const RasterBenchOptions& options);

// ---- the llvmpipe peer ----------------------------------------------------------------------
// The same cases drawn by Mesa's llvmpipe through EGL surfaceless (desktop GL 3.3 core, FBOs, no
// window): the same geometry (raster_scene.h), the same clears in every timed frame, the same
// state, programs written as GLSL. glFinish brackets each frame; one untimed warm-up frame (the
// shaders are compiled at the first draw), then `repetitions` timed frames; an occlusion query
// (GL_SAMPLES_PASSED) around the case's draws counts the samples that passed.

// True when this build has the peer (EGL and desktop GL were found at configure time).
bool rasterPeerBuilt();

struct RasterPeerResult {
    std::string name;
    double msMedian = 0, msMin = 0;
    uint64_t triangles = 0, samplesPassed = 0;
};

// Runs the peer in this process (the driver and LP_NUM_THREADS are whatever the environment
// says). Fails with the reason when EGL, the context or llvmpipe is not available.
cf::Result<std::vector<RasterPeerResult>> runRasterPeerInProcess(uint32_t repetitions, const std::string& only);

// Runs the peer in a child process (this executable's hidden `bench raster-peer`) with
// LIBGL_ALWAYS_SOFTWARE=1, GALLIUM_DRIVER=llvmpipe and LP_NUM_THREADS=threads: llvmpipe reads its
// thread count once, when the driver loads.
cf::Result<std::vector<RasterPeerResult>> runRasterPeerChild(uint32_t threads, uint32_t repetitions, const std::string& only);

}  // namespace cf::bench

#include <ostream>

namespace cf::bench {

// `cellframe bench raster [--json] [--csv FILE] [--reps N] [--threads 1,2] [--case NAME]`.
struct RasterBenchCommand {
    RasterBenchOptions options;
    bool json = false;
    std::string csvPath;
    std::string peer;  // "llvmpipe": run the peer at each thread count in the same invocation
};
// Human output is a table with the llvmpipe column and the ratio; --json prints one object per
// case per line: "name", "threads", "ms_median", "ms_min", "llvmpipe_ms", "ratio", … Without a
// peer the llvmpipe column and ratio come from kRasterCases' table; with `--peer llvmpipe` they
// come from the peer's run at the same thread count ("llvmpipe_ms", "llvmpipe_ms_min",
// "llvmpipe_samples_passed", "llvmpipe_triangles"; the table's figure as "llvmpipe_table_ms").
cf::Status runRasterBenchCommand(const RasterBenchCommand& command, std::ostream& out);

// The hidden `cellframe bench raster-peer [--reps N] [--case NAME]`: the peer in this process,
// one JSON object per case per line on stdout, or one {"error": …} line and a failure.
struct RasterPeerCommand {
    uint32_t repetitions = 5;
    std::string only;
};
cf::Status runRasterPeerCommand(const RasterPeerCommand& command, std::ostream& out);

}  // namespace cf::bench
