// `cellframe stress`: the fence-guarded block allocator under randomized SPU and RSX timing with
// the reuse checker on, optionally with an injected bug (DESIGN.md "Command-line contract").
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "app/frame_driver.h"

namespace cf::app {

struct StressOptions {
    double seconds = 5.0;
    int spus = 6;
    uint32_t blocks = 16;
    uint32_t blockSize = 1024;
    uint64_t seed = 1;
    std::string inject = "none";
    bool json = false;
};

// Validates the options (a usage error names the option) and builds the run's configuration.
Result<FrameRunConfig> stressConfig(const StressOptions& o);
nlohmann::json stressJson(const StressOptions& o, const FrameRunResult& r);
std::string formatStressSummary(const StressOptions& o, const FrameRunResult& r);
// Runs it; returns the exit code of the contract (0, 4 on an RSX fault, 5 on violations).
int runStress(const StressOptions& o, std::ostream& out);

}  // namespace cf::app
