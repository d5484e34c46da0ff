// The synthetic workload of `cellframe stress --workload synthetic` and `cellframe bench alloc`:
// display-list jobs whose sub-lists are random-length groups of state commands (transform
// constants — per-frame GPU data carried in the command buffer, as on the RSX — and depth-bounds
// state), run back to back through the display-list runner. The content is a pure function of
// (seed, frame, slot), so the executed command stream is the same for any SPU count and timing.
#pragma once

#include <cstdint>
#include <vector>

#include "cmdbuf/gcm.h"
#include "display/runner.h"

namespace cf::display::testing {

struct SyntheticWorkload {
    uint32_t jobsPerFrame = 16;
    uint32_t minGroups = 2, maxGroups = 48;  // command groups per sub-list (each ≤ kMaxGroupWords)
    uint64_t seed = 1;
};
// The largest group: an upload of 32 transform constants. Groups are written with no budget; each
// packet chains to the next chunk when it does not fit.
inline constexpr uint32_t kMaxGroupWords = static_cast<uint32_t>(cmdbuf::gcm::transformConstantWords(32));

// Frame `frame`'s jobs.
std::vector<ListJob> syntheticFrame(const SyntheticWorkload& workload, uint64_t frame);

struct SyntheticRun {
    RunnerConfig runner;
    SyntheticWorkload workload;
    uint64_t frames = 0;    // stop after this many frames (0: after `seconds`)
    double seconds = 1.0;
};

struct SyntheticResult {
    ChainedResult run;
    ReuseReport reuse;
    uint64_t streamHash = 0;  // with runner.hashStream
    uint64_t streamCommands = 0;
};

// CHECKs the configuration's invariants (the CLI validates user input before).
SyntheticResult runSynthetic(const SyntheticRun& config);

}  // namespace cf::display::testing
