// `cellframe bench alloc`: the three command-memory strategies on one synthetic frame workload
// (docs/PERF.md "Allocator").
//
// The workload is display::testing's synthetic one (display/testing/synthetic.h), run through the
// display-list runner — the same runner `cellframe render` uses: per frame N display-list jobs, each
// writing a sub-list of a uniformly distributed number of command groups (transform-constant
// loads — the per-frame GPU data, carried in command memory as the RSX's inline constant loads —
// and depth-bounds state), consumed by the emulated RSX in the modelled-GPU mode, either held to
// its timing model's clock ("model") or as fast as the host allows ("fast"). Every case is one
// strategy × SPU count × block size (for ring and double buffer: the chunk a writer takes).
//
// Ring and double buffer get twice the worst-case frame in chunks (what double buffering needs to
// never fail); their peak memory is what they actually needed of it. Fenced blocks get a pool of
// poolBytes (2..184 blocks: each block needs its own user label), which is the point of the
// Killzone allocator: blocks are recycled within the frame, so a pool smaller than two frames
// suffices. The runner's guarantee of progress (docs/ALLOCATOR.md "Progress") means a small pool
// shows up as SPU stall, never as a failed claim or a deadlock. Its peak is the highest block ever
// claimed (docs/ALLOCATOR.md "Where a claim looks": a claim goes above the blocks claimed before
// only when all of them were busy).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "common/error.h"

namespace cf::bench {

struct AllocBenchOptions {
    bool quick = false;              // few frames, few cases: a smoke run of a few seconds
    uint64_t frames = 0;             // frames per case and repetition (0: 300, 20 when quick)
    int repetitions = 0;             // 0: 3 (1 when quick); figures are medians over them
    std::vector<int> spus;           // empty: 1..6 (1,6 when quick)
    std::vector<uint32_t> blockSizes;  // bytes; empty: 1024,4096,16384 (4096 when quick)
    std::vector<std::string> strategies;  // empty: blocks, ring, double
    std::string gpu = "model";       // "model" (timing model's speed) or "fast"
    uint32_t poolBytes = 128u << 10;  // fenced blocks' pool (clamped to 2..184 blocks)
    uint32_t jobsPerFrame = 32;
    uint32_t minGroups = 2, maxGroups = 48;
    uint64_t seed = 1;
};

struct AllocBenchResult {
    std::string strategy;     // "blocks", "ring", "double"
    int spus = 0;
    uint32_t blockBytes = 0;
    std::string gpu;
    uint32_t jobsPerFrame = 0;
    uint64_t frames = 0;      // per repetition
    int repetitions = 0;
    size_t budgetBytes = 0;   // memory the strategy was given
    uint32_t blockCount = 0;  // fenced blocks only
    // Medians over the repetitions:
    double peakBytes = 0;
    double memMeanBytes = 0, memMaxBytes = 0;  // bytes in use, sampled at each frame start
    double stallMeanUs = 0;   // CPU stall per frame: SPU claim waits + PPU frame and window waits
    double stallMaxUs = 0;    // the worst frame
    double spuStallUs = 0;    // of stallMeanUs: SPU claimers waiting for memory, per frame
    double ppuWaitUs = 0;     // of stallMeanUs: the PPU waiting (frame fence, main list, sub-list window)
    double starvationPct = 0; // RSX time spent spinning on unpatched slots
    double latencyMeanFrames = 0, latencyMaxFrames = 0;
    double claimNsMedian = 0, claimNsP99 = 0;  // uncontended claims (alloc::ClaimTimer, its cost taken off)
    double timerNs = 0;       // what the claim timer adds to a sample (taken off every sample), ns
    double timerTicksPerNs = 0;  // the claim timer's conversion (time-stamp counter ticks per ns)
    double framesPerS = 0;
    uint64_t claims = 0;      // of the first repetition
    uint64_t listFailures = 0, faults = 0;  // summed over repetitions (should be 0)
    std::vector<uint64_t> memorySamples;    // of the first repetition, at most 64 (evenly spaced)
    // Same invocation, same SPU count and block size: this case over the double buffer's.
    double peakVsDouble = 0, stallVsDouble = 0;  // 0 when there is no double-buffer case
};

// Runs the cases (repetitions outermost, so noise spreads over all cases). Prints nothing.
std::vector<AllocBenchResult> runAllocBench(const AllocBenchOptions& options);

// One JSON object (one line) per case with the keys "strategy", "spus", "block_size", "gpu",
// "jobs_per_frame", "frames", "reps", "budget_bytes", "block_count", "peak_bytes",
// "mem_mean_bytes", "mem_max_bytes", "mem_samples", "stall_mean_us", "stall_max_us", "spu_stall_us", "ppu_wait_us",
// "starvation_pct", "latency_mean_frames", "latency_max_frames", "claim_ns_median", "claim_ns_p99",
// "timer_ns", "timer_ticks_per_ns", "frames_per_s", "claims", "list_failures", "faults", "peak_vs_double",
// "stall_vs_double".
std::string formatAllocJsonLines(const std::vector<AllocBenchResult>& results);
std::string formatAllocTable(const std::vector<AllocBenchResult>& results);
std::string formatAllocCsv(const std::vector<AllocBenchResult>& results);  // no mem_samples

struct AllocBenchCommand {
    AllocBenchOptions options;
    bool json = false;      // JSON lines on `out` instead of the table
    std::string csvPath;    // also write CSV here
    std::string plotPath;   // also draw peak memory and stalls per strategy (needs matplotlib)
};

// The whole subcommand: validates the options (usage errors name the option; --plot without
// matplotlib is refused before anything runs), runs, prints, writes the CSV and the plot.
cf::Status runAllocBenchCommand(const AllocBenchCommand& command, std::ostream& out);

}  // namespace cf::bench
