// `cellframe bench jobs`: the SPU pool against oneTBB on the same workloads, in one invocation.
//
// Cases (each for SPU counts 1..6):
//   empty          N empty jobs submitted, then one wait; every strategy. The pool's figure has a
//                  job on the pool submit them as job lists of 64 (submitList) and wait, running
//                  jobs meanwhile — its submitter is one of its threads, as oneTBB's is. Also
//                  reported: the same job submitting one by one (submit), and the calling (PPU)
//                  thread submitting one by one from outside the pool.
//   forkjoin64     64 empty jobs submitted, then waited for; repeated, latency per fork/join;
//                  every strategy; the same three submitters.
//   parallel_for   N jobs of ~5 µs of arithmetic each (calibrated once per invocation); every
//                  strategy.
//   dma_strict     N jobs with a DMA input list of 4 × 4 KB and a 4 KB output (XOR of the inputs),
//   dma_direct     in strict and in direct mode; work stealing. The strict case reports the
//                  overhead of the local-store copies relative to direct.
// oneTBB runs each workload in a tbb::task_arena of the same thread count (the submitting thread
// is one of them, as TBB intends) with a tbb::task_group, under a global_control allowing that
// many threads. Figures are medians of the repetitions; each side gets one untimed warm-up.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "common/error.h"

namespace cf::bench {

struct JobsBenchOptions {
    bool quick = false;             // smaller N and 3 repetitions: a smoke run of a few seconds
    int repetitions = 0;            // 0 = 5 (3 when quick)
    std::vector<int> spus{1, 2, 3, 4, 5, 6};
    std::vector<std::string> cases;  // empty = all
};

struct JobsBenchResult {
    std::string name;      // case name
    int spus = 0;
    std::string strategy;  // "fifo", "stealing", "priority"
    std::string mode;      // "strict" or "direct"
    uint64_t jobs = 0;     // jobs per repetition
    int repetitions = 0;
    double jobsPerS = 0;
    double tbbJobsPerS = 0;
    double ratio = 0;        // jobsPerS / tbbJobsPerS
    double latencyUs = 0;    // forkjoin64: median time of one fork/join
    double tbbLatencyUs = 0;
    // empty, forkjoin64: the pool's rate (and fork/join latency) with other submitters: a job
    // submitting one by one, and the PPU thread submitting one by one from outside.
    double spuJobsPerS = 0;
    double ppuJobsPerS = 0;
    double spuLatencyUs = 0;
    double ppuLatencyUs = 0;
    uint64_t dmaBytesPerJob = 0;  // dma cases: bytes moved per job in strict mode
    double overheadPct = 0;       // dma_strict: time per job over dma_direct's, in percent
};

// The case names, in run order.
const std::vector<std::string>& jobsBenchCaseNames();

// How much of the machine the run got: the speedup of one busy thread per hardware thread over a
// single one (2.0 on an idle 2-core machine; 1.0 when another process takes a core).
struct HostParallelism {
    int hardwareThreads = 0;
    double speedupBefore = 0;  // measured before the first case
    double speedupAfter = 0;   // and after the last
};

struct JobsBenchReport {
    HostParallelism host;
    std::vector<JobsBenchResult> results;
};

// Runs the cases. Prints nothing.
JobsBenchReport runJobsBench(const JobsBenchOptions& options);

// One JSON object (one line) per result, with the keys "name", "spus", "strategy", "mode",
// "jobs", "reps", "jobs_per_s", "tbb_jobs_per_s", "ratio", "host_speedup" (the smaller of the two
// HostParallelism figures), and per case "submitter", "spu_jobs_per_s", "ppu_jobs_per_s" (empty,
// forkjoin64), "latency_us", "tbb_latency_us", "spu_latency_us", "ppu_latency_us" (forkjoin64),
// "dma_bytes_per_job", "overhead_pct".
std::string formatJobsJsonLines(const JobsBenchReport& report);
// A short aligned table for people, under a line describing the host.
std::string formatJobsTable(const JobsBenchReport& report);
// The same columns as CSV with a header row.
std::string formatJobsCsv(const JobsBenchReport& report);

struct JobsBenchCommand {
    JobsBenchOptions options;
    bool json = false;    // JSON lines on `out` instead of the table
    std::string csvPath;  // also write CSV here
};

// The whole subcommand: validates the options (an unknown case or an SPU count outside 1..6 is
// a usage error), runs, prints, writes the CSV.
cf::Status runJobsBenchCommand(const JobsBenchCommand& command, std::ostream& out);

}  // namespace cf::bench
