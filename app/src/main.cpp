// cellframe: the command line. Subcommands are registered only once they work.
#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "app/disasm_command.h"
#include "app/replay_command.h"
#include "app/stress_command.h"
#include "bench/alloc_bench.h"
#include "bench/jobs_bench.h"
#include "bench/raster_bench.h"
#include "common/error.h"

namespace {

int fail(const cf::Error& e) {
    std::fprintf(stderr, "cellframe: error: %s\n", e.message().c_str());
    return static_cast<int>(e.code);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App cli{"cellframe: a simulator of the PlayStation 3 rendering architecture of Killzone 2 "
                 "(SPU-written display lists, fence-guarded blocks, an emulated RSX)",
                 "cellframe"};
    cli.set_version_flag("--version", "cellframe " CELLFRAME_VERSION);
    cli.require_subcommand(1);

    cf::app::DisasmOptions disasm;
    CLI::App* disasmCmd = cli.add_subcommand("disasm", "List a command stream: one line per RSX command");
    disasmCmd->add_option("FILE", disasm.path, "The stream to list")->required();
    disasmCmd->add_flag("--raw", disasm.raw, "FILE holds raw little-endian 32-bit RSX words");

    cf::app::ReplayOptions replay;
    bool replayJson = false;
    CLI::App* replayCmd = cli.add_subcommand("replay", "Execute a command stream on a fresh emulated RSX and report the outcome");
    replayCmd->add_option("FILE", replay.path, "The stream to execute")->required();
    replayCmd->add_flag("--raw", replay.raw, "FILE holds raw little-endian 32-bit RSX words (placed at IO offset 0)");
    replayCmd->add_flag("--json", replayJson, "Print the outcome as JSON on stdout");
    replayCmd->add_option("--watchdog-ms", replay.watchdogMs, "A wait longer than this is a hang fault")
        ->check(CLI::PositiveNumber);

    CLI::App* benchCmd = cli.add_subcommand("bench", "Strategy benchmarks");
    benchCmd->require_subcommand(1);
    cf::bench::JobsBenchCommand benchJobs;
    CLI::App* benchJobsCmd =
        benchCmd->add_subcommand("jobs", "The SPU pool against oneTBB: empty jobs, fork/join, parallel-for, DMA");
    benchJobsCmd->add_flag("--json", benchJobs.json, "One JSON object per case on stdout");
    benchJobsCmd->add_option("--csv", benchJobs.csvPath, "Also write the results as CSV to FILE");
    benchJobsCmd->add_flag("--quick", benchJobs.options.quick, "Small sizes and 3 repetitions (a smoke run)");
    benchJobsCmd->add_option("--reps", benchJobs.options.repetitions, "Repetitions per case (median reported)");
    benchJobsCmd->add_option("--spus", benchJobs.options.spus, "SPU counts to run (default 1..6)")->delimiter(',');
    benchJobsCmd->add_option("--case", benchJobs.options.cases, "Run only these cases")->delimiter(',');

    cf::bench::AllocBenchCommand benchAlloc;
    CLI::App* benchAllocCmd = benchCmd->add_subcommand(
        "alloc", "The command-memory strategies (blocks, ring, double) on a synthetic frame workload: memory, stalls, claim cost");
    benchAllocCmd->add_flag("--json", benchAlloc.json, "One JSON object per case on stdout");
    benchAllocCmd->add_option("--csv", benchAlloc.csvPath, "Also write the results as CSV to FILE");
    benchAllocCmd->add_option("--plot", benchAlloc.plotPath, "Also draw peak memory and stalls per strategy to FILE.png (needs python3-matplotlib)");
    benchAllocCmd->add_flag("--quick", benchAlloc.options.quick, "Few frames, few cases, 1 repetition (a smoke run)");
    benchAllocCmd->add_option("--reps", benchAlloc.options.repetitions, "Repetitions per case (median reported)")
        ->check(CLI::Range(1, 100));
    benchAllocCmd->add_option("--frames", benchAlloc.options.frames, "Frames per case and repetition")
        ->check(CLI::Range(uint64_t{1}, uint64_t{1'000'000}));
    benchAllocCmd->add_option("--spus", benchAlloc.options.spus, "SPU counts to run (default 1..6)")->delimiter(',');
    benchAllocCmd->add_option("--block-size", benchAlloc.options.blockSizes, "Block (chunk) sizes in bytes (default 1024,4096,16384)")
        ->delimiter(',');
    benchAllocCmd->add_option("--strategy", benchAlloc.options.strategies, "Strategies to run: blocks, ring, double (default all)")
        ->delimiter(',');
    benchAllocCmd->add_option("--gpu", benchAlloc.options.gpu, "RSX consumption: model (the timing model's speed) or fast");
    benchAllocCmd->add_option("--pool", benchAlloc.options.poolBytes, "Fenced blocks' pool in bytes (2..184 blocks; default 131072)");
    benchAllocCmd->add_option("--jobs", benchAlloc.options.jobsPerFrame, "Display-list jobs per frame");
    benchAllocCmd->add_option("--seed", benchAlloc.options.seed, "Seed of the frame content");

    cf::app::StressOptions stress;
    CLI::App* stressCmd = cli.add_subcommand(
        "stress", "Fence-reuse stress: the block allocator under random SPU/RSX timing, checked independently of the fences");
    stressCmd->add_option("--seconds", stress.seconds, "How long to run");
    stressCmd->add_option("--spus", stress.spus, "SPU worker threads (1..6)");
    stressCmd->add_option("--blocks", stress.blocks, "Number of fence-guarded blocks (small counts make reuse constant)");
    stressCmd->add_option("--block-size", stress.blockSize, "Bytes per block");
    stressCmd->add_option("--seed", stress.seed, "Seed of the frame content and the timing");
    stressCmd->add_option("--inject", stress.inject, "A deliberate bug: none, early-free, skip-fence, reuse-unfenced");
    stressCmd->add_flag("--json", stress.json, "Print the result as JSON on stdout");

    cf::bench::RasterBenchCommand benchRaster;
    CLI::App* benchRasterCmd = benchCmd->add_subcommand(
        "raster", "The rasterizer on llvmpipe's workloads: G-buffer grids, MSAA, resolve, sun, PCF, 100 lights");
    benchRasterCmd->add_flag("--json", benchRaster.json, "One JSON object per case and thread count on stdout");
    benchRasterCmd->add_option("--csv", benchRaster.csvPath, "Also write the results as CSV to FILE");
    benchRasterCmd->add_option("--reps", benchRaster.options.repetitions, "Repetitions per case (median reported)")
        ->check(CLI::PositiveNumber);
    benchRasterCmd->add_option("--threads", benchRaster.options.threads, "Raster thread counts to run (default 1,2)")
        ->delimiter(',');
    benchRasterCmd->add_option("--case", benchRaster.options.only, "Run only this case");

    // CLI11 reports an unknown subcommand only as "a subcommand is required"; name it instead.
    std::string known;
    bool isKnown = false;
    for (CLI::App* sub : cli.get_subcommands({})) {
        known += (known.empty() ? "" : ", ") + sub->get_name();
        if (argc > 1 && sub->check_name(argv[1])) isKnown = true;
    }
    if (argc > 1 && argv[1][0] != '-' && !isKnown) {
        std::fprintf(stderr, "cellframe: error: unknown subcommand '%s' (available: %s)\n", argv[1], known.c_str());
        return static_cast<int>(cf::ExitCode::kUsage);
    }
    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = cli.exit(e);
        return code == 0 ? 0 : static_cast<int>(cf::ExitCode::kUsage);
    }

    if (disasmCmd->parsed()) {
        cf::Status s = cf::app::runDisasm(disasm, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    if (replayCmd->parsed()) {
        auto r = cf::app::replayRaw(replay);
        if (!r) return fail(r.error());
        std::cout << (replayJson ? r->json.dump(2) + "\n" : cf::app::formatReplayTable(*r));
        std::cout.flush();
        if (r->fault) {
            std::fprintf(stderr, "cellframe: RSX fault (%s) at get=0x%x, word 0x%08x: %s\n",
                         cf::gpu::faultKindName(r->fault->kind), r->fault->get, r->fault->word, r->fault->message.c_str());
            return static_cast<int>(cf::ExitCode::kGpuFault);
        }
        return 0;
    }
    if (stressCmd->parsed()) return cf::app::runStress(stress, std::cout);
    if (benchRasterCmd->parsed()) {
        cf::Status s = cf::bench::runRasterBenchCommand(benchRaster, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    if (benchAllocCmd->parsed()) {
        cf::Status s = cf::bench::runAllocBenchCommand(benchAlloc, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    if (benchJobsCmd->parsed()) {
        cf::Status s = cf::bench::runJobsBenchCommand(benchJobs, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    return static_cast<int>(cf::ExitCode::kUsage);
}
