// `cellframe bench frame`: the built-in level rendered at 1280×720 with 2× MSAA (by default),
// several frames, median host time per pass and in total beside the timing model's estimate.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include "common/error.h"

namespace cf::bench {

struct FrameBenchCommand {
    std::string scene = "builtin:street";
    std::string size = "1280x720";
    uint32_t msaa = 2;
    int spus = 6;
    uint32_t frames = 5;        // timed frames (one warm-up frame before them)
    uint32_t rasterThreads = 0; // 0 = one per host core
    float detail = 1.0f;
    bool quick = false;         // 320x180, detail 0.25, 2 frames: a smoke run
    bool json = false;
    std::string csvPath;
};

// Human output is a table of passes (median host ms, est. RSX ms, fragments); --json prints
// one object: "scene", "size", "msaa", "spus", "frames", "host_ms" (median total), "passes"
// [{"name", "host_ms", "est_rsx_ms", "fragments_shaded", …}], "triangles", "setup_ms" (scene
// build + bake + upload).
cf::Status runFrameBenchCommand(const FrameBenchCommand& command, std::ostream& out);

}  // namespace cf::bench
