// `cellframe stress`: the display-list runner under randomized SPU and RSX timing with the reuse
// checker and poisoning on, optionally with an injected bug (DESIGN.md "Command-line contract").
// Two workloads: `synthetic` (display::testing's state-command lists, chained frames) and
// `frame` (the renderer's own display-list jobs; every frame's image is compared with the first).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "display/testing/synthetic.h"

namespace cf::app {

struct StressOptions {
    std::string workload = "synthetic";  // synthetic | frame
    double seconds = 5.0;
    int spus = 6;
    std::string allocator = "blocks";    // blocks | ring | double
    uint32_t blocks = 0;                 // 0: the workload's default (synthetic 16, frame 184)
    uint32_t blockSize = 0;              // 0: the workload's default (synthetic 1024, frame 4096)
    uint64_t seed = 1;
    std::string inject = "none";
    bool json = false;
    // The frame workload.
    std::string scene = "builtin:street";
    std::string camera;
    std::string size = "320x180";
    uint32_t msaa = 2;
    float detail = 0.25f;                // builtin:street only
};

// Validates the synthetic workload's options (a usage error names the option) and builds the run.
Result<display::testing::SyntheticRun> stressConfig(const StressOptions& o);
// Runs it; returns the exit code of the contract (0, 2 usage, 3 bad scene, 4 on an RSX fault,
// 5 on violations or differing frames).
int runStress(const StressOptions& o, std::ostream& out, std::ostream& err);

}  // namespace cf::app
