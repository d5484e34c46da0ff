#include "bench/alloc_bench.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "allocator/allocator.h"
#include "allocator/fence.h"
#include "display/labels.h"
#include "display/testing/synthetic.h"

namespace cf::bench {
namespace {

using alloc::StrategyKind;

constexpr uint32_t kMaxBlocks = display::labels::kMaxBlocks;
constexpr size_t kKeptSamples = 64;
constexpr const char* kPython = "/usr/bin/python3";

cf::Error usage(std::string option, std::string what, std::string why) {
    return cf::Error{std::move(what), std::move(option), std::move(why), cf::ExitCode::kUsage};
}

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double percentile(std::vector<uint32_t>& v, double p) {
    if (v.empty()) return 0;
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}

// What the claim timer adds to every sample (taken off each; alloc::ClaimTimer), in ns.
double timerCostNs() { return alloc::ClaimTimer::overheadTicks() / alloc::ClaimTimer::ticksPerNs(); }

struct Defaults {
    uint64_t frames;
    int repetitions;
    std::vector<int> spus;
    std::vector<uint32_t> blockSizes;
};

Defaults defaultsFor(const AllocBenchOptions& o) {
    Defaults d = o.quick ? Defaults{20, 1, {1, 6}, {4096}} : Defaults{300, 3, {1, 2, 3, 4, 5, 6}, {1024, 4096, 16384}};
    if (o.frames) d.frames = o.frames;
    if (o.repetitions > 0) d.repetitions = o.repetitions;
    if (!o.spus.empty()) d.spus = o.spus;
    if (!o.blockSizes.empty()) d.blockSizes = o.blockSizes;
    return d;
}

// The chunks the longest sub-list can take, as the driver bounds it (every group at most 39
// words, plus the chaining words).
uint32_t maxChunksPerList(const AllocBenchOptions& o, uint32_t blockBytes) {
    const uint32_t listWords = o.maxGroups * 39 + 16;
    const uint32_t usable = blockBytes / 4 - 1 - 2 * alloc::CommandAllocator::kSyncWords - 39;
    return listWords / std::max(1u, usable) + 2;
}

struct Case {
    StrategyKind kind;
    int spus;
    uint32_t blockBytes;
};

display::testing::SyntheticRun caseConfig(const AllocBenchOptions& o, const Case& c, uint64_t frames, int rep, size_t& budget) {
    budget = size_t{2} * o.jobsPerFrame * maxChunksPerList(o, c.blockBytes) * c.blockBytes;
    display::testing::SyntheticRun f;
    f.runner.alloc.kind = c.kind;
    f.runner.alloc.blockBytes = c.blockBytes;
    f.runner.alloc.measureClaims = true;
    f.runner.alloc.failWhenFull = false;  // a claimer waits: that is the stall time measured
    if (c.kind == StrategyKind::kFencedBlocks) {
        f.runner.alloc.blockCount = static_cast<uint32_t>(std::clamp<size_t>(o.poolBytes / c.blockBytes, 2, kMaxBlocks));
        budget = size_t{f.runner.alloc.blockCount} * c.blockBytes;
    } else {
        f.runner.alloc.regionBytes = budget;
    }
    f.runner.spus = c.spus;
    f.runner.localMemoryBytes = size_t{1} << 20;
    f.runner.noise.seed = o.seed + static_cast<uint64_t>(rep);
    f.runner.paceRsx = o.gpu == "model";
    f.runner.watchdogMs = 2000;
    f.workload.jobsPerFrame = o.jobsPerFrame;
    f.workload.minGroups = o.minGroups;
    f.workload.maxGroups = o.maxGroups;
    f.workload.seed = o.seed;  // the same frames for every case
    f.frames = frames;
    return f;
}

struct RepFigures {
    double peak, memMean, memMax, stallMean, stallMax, spuStall, ppuWait, starvation, latMean, latMax, claimMedian, claimP99, fps;
};

RepFigures figuresOf(display::ChainedResult& r) {
    RepFigures f{};
    const double frames = static_cast<double>(std::max<uint64_t>(1, r.frames));
    f.peak = static_cast<double>(r.alloc.peakBytes);
    if (!r.memorySamples.empty()) {
        double sum = 0, mx = 0;
        for (uint64_t b : r.memorySamples) {
            sum += static_cast<double>(b);
            mx = std::max(mx, static_cast<double>(b));
        }
        f.memMean = sum / static_cast<double>(r.memorySamples.size());
        f.memMax = mx;
    }
    f.stallMean = static_cast<double>(r.alloc.stallNs + r.alloc.frameWaitNs) / frames / 1000.0;
    f.stallMax = static_cast<double>(r.maxFrameStallNs) / 1000.0;
    f.spuStall = static_cast<double>(r.alloc.stallNs) / frames / 1000.0;
    f.ppuWait = static_cast<double>(r.alloc.frameWaitNs) / frames / 1000.0;
    f.starvation = r.rsxBusyNs ? 100.0 * static_cast<double>(r.starvationNs) / static_cast<double>(r.rsxBusyNs) : 0;
    f.latMean = r.meanFrameLatency;
    f.latMax = static_cast<double>(r.maxFrameLatency);
    f.claimMedian = percentile(r.alloc.claimNs, 0.5);
    f.claimP99 = percentile(r.alloc.claimNs, 0.99);
    f.fps = r.seconds > 0 ? static_cast<double>(r.frames) / r.seconds : 0;
    return f;
}

std::string fmt(double v, int decimals) {
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", decimals, v);
    return b;
}

std::string shellQuote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::filesystem::path plotScript() { return std::filesystem::path(CELLFRAME_SOURCE_DIR) / "tools" / "plot_alloc_bench.py"; }

}  // namespace

std::vector<AllocBenchResult> runAllocBench(const AllocBenchOptions& o) {
    const Defaults d = defaultsFor(o);
    std::vector<StrategyKind> kinds;
    if (o.strategies.empty()) kinds = {StrategyKind::kFencedBlocks, StrategyKind::kRing, StrategyKind::kDoubleBuffer};
    for (const std::string& s : o.strategies) kinds.push_back(*alloc::parseStrategy(s));
    std::vector<Case> cases;
    for (uint32_t bs : d.blockSizes)
        for (int spus : d.spus)
            for (StrategyKind k : kinds) cases.push_back({k, spus, bs});

    const double timer = timerCostNs();
    std::vector<std::vector<RepFigures>> figs(cases.size());
    std::vector<AllocBenchResult> results(cases.size());
    for (int rep = 0; rep < d.repetitions; ++rep) {
        for (size_t i = 0; i < cases.size(); ++i) {
            size_t budget = 0;
            const display::testing::SyntheticRun cfg = caseConfig(o, cases[i], d.frames, rep, budget);
            display::ChainedResult r = display::testing::runSynthetic(cfg).run;
            AllocBenchResult& out = results[i];
            out.listFailures += r.listFailures;
            out.faults += r.faults;
            if (rep == 0) {
                out.strategy = std::string(alloc::strategyName(cases[i].kind));
                out.spus = cases[i].spus;
                out.blockBytes = cases[i].blockBytes;
                out.gpu = o.gpu;
                out.jobsPerFrame = o.jobsPerFrame;
                out.frames = d.frames;
                out.repetitions = d.repetitions;
                out.budgetBytes = budget;
                out.blockCount = cases[i].kind == StrategyKind::kFencedBlocks ? cfg.runner.alloc.blockCount : 0;
                out.claims = r.alloc.claims;
                out.timerNs = timer;
                out.timerTicksPerNs = alloc::ClaimTimer::ticksPerNs();
                const size_t n = r.memorySamples.size();
                const size_t keep = std::min(n, kKeptSamples);
                for (size_t k = 0; k < keep; ++k) out.memorySamples.push_back(r.memorySamples[k * n / keep]);
            }
            figs[i].push_back(figuresOf(r));
        }
    }
    for (size_t i = 0; i < cases.size(); ++i) {
        auto med = [&](double RepFigures::*m) {
            std::vector<double> v;
            for (const RepFigures& f : figs[i]) v.push_back(f.*m);
            return median(std::move(v));
        };
        AllocBenchResult& r = results[i];
        r.peakBytes = med(&RepFigures::peak);
        r.memMeanBytes = med(&RepFigures::memMean);
        r.memMaxBytes = med(&RepFigures::memMax);
        r.stallMeanUs = med(&RepFigures::stallMean);
        r.stallMaxUs = med(&RepFigures::stallMax);
        r.spuStallUs = med(&RepFigures::spuStall);
        r.ppuWaitUs = med(&RepFigures::ppuWait);
        r.starvationPct = med(&RepFigures::starvation);
        r.latencyMeanFrames = med(&RepFigures::latMean);
        r.latencyMaxFrames = med(&RepFigures::latMax);
        r.claimNsMedian = med(&RepFigures::claimMedian);
        r.claimNsP99 = med(&RepFigures::claimP99);
        r.framesPerS = med(&RepFigures::fps);
    }
    // Ratios against the double buffer of the same invocation: on a noisy host they compare
    // figures taken under the same load.
    std::map<std::tuple<int, uint32_t>, const AllocBenchResult*> doubles;
    for (const AllocBenchResult& r : results)
        if (r.strategy == "double") doubles[{r.spus, r.blockBytes}] = &r;
    for (AllocBenchResult& r : results) {
        auto it = doubles.find({r.spus, r.blockBytes});
        if (it == doubles.end()) continue;
        const AllocBenchResult& dbl = *it->second;
        r.peakVsDouble = dbl.peakBytes > 0 ? r.peakBytes / dbl.peakBytes : 0;
        r.stallVsDouble = dbl.stallMeanUs > 0 ? r.stallMeanUs / dbl.stallMeanUs : 0;
    }
    return results;
}

std::string formatAllocJsonLines(const std::vector<AllocBenchResult>& results) {
    std::string s;
    for (const AllocBenchResult& r : results) {
        nlohmann::json j;
        j["strategy"] = r.strategy;
        j["spus"] = r.spus;
        j["block_size"] = r.blockBytes;
        j["gpu"] = r.gpu;
        j["jobs_per_frame"] = r.jobsPerFrame;
        j["frames"] = r.frames;
        j["reps"] = r.repetitions;
        j["budget_bytes"] = r.budgetBytes;
        j["block_count"] = r.blockCount;
        j["peak_bytes"] = r.peakBytes;
        j["mem_mean_bytes"] = r.memMeanBytes;
        j["mem_max_bytes"] = r.memMaxBytes;
        j["mem_samples"] = r.memorySamples;
        j["stall_mean_us"] = r.stallMeanUs;
        j["stall_max_us"] = r.stallMaxUs;
        j["spu_stall_us"] = r.spuStallUs;
        j["ppu_wait_us"] = r.ppuWaitUs;
        j["starvation_pct"] = r.starvationPct;
        j["latency_mean_frames"] = r.latencyMeanFrames;
        j["latency_max_frames"] = r.latencyMaxFrames;
        j["claim_ns_median"] = r.claimNsMedian;
        j["claim_ns_p99"] = r.claimNsP99;
        j["timer_ns"] = r.timerNs;
        j["timer_ticks_per_ns"] = r.timerTicksPerNs;
        j["frames_per_s"] = r.framesPerS;
        j["claims"] = r.claims;
        j["list_failures"] = r.listFailures;
        j["faults"] = r.faults;
        j["peak_vs_double"] = r.peakVsDouble;
        j["stall_vs_double"] = r.stallVsDouble;
        s += j.dump() + "\n";
    }
    return s;
}

std::string formatAllocTable(const std::vector<AllocBenchResult>& results) {
    std::ostringstream s;
    char line[320];
    std::snprintf(line, sizeof line, "%-8s %4s %6s %9s %9s %6s %10s %9s %9s %10s %7s %7s %8s %8s %7s %5s\n", "strategy", "spus", "block",
                  "peak KiB", "mean KiB", "vsDbl", "stall us/f", "SPU us/f", "PPU us/f", "worst us", "starve%", "latency",
                  "claim ns", "p99 ns", "fps", "fails");
    // (vsDbl: peak memory over the double buffer's of the same SPU count and block size.)
    s << line;
    for (const AllocBenchResult& r : results) {
        std::snprintf(line, sizeof line, "%-8s %4d %6u %9.1f %9.1f %6s %10.1f %9.1f %9.1f %10.1f %7.1f %7.2f %8.0f %8.0f %7.0f %5llu\n",
                      r.strategy.c_str(), r.spus, r.blockBytes, r.peakBytes / 1024.0, r.memMeanBytes / 1024.0,
                      r.peakVsDouble > 0 ? fmt(r.peakVsDouble, 2).c_str() : "-", r.stallMeanUs, r.spuStallUs, r.ppuWaitUs,
                      r.stallMaxUs, r.starvationPct, r.latencyMeanFrames, r.claimNsMedian, r.claimNsP99, r.framesPerS,
                      static_cast<unsigned long long>(r.listFailures + r.faults));
        s << line;
    }
    if (!results.empty())
        s << "(" << results.front().gpu << " GPU, " << results.front().jobsPerFrame << " jobs/frame, " << results.front().frames
          << " frames x " << results.front().repetitions << " reps, medians; claims timed with the time-stamp counter at "
          << fmt(results.front().timerTicksPerNs, 3) << " ticks/ns, its own " << fmt(results.front().timerNs, 1)
          << " ns taken off each)\n";
    return s.str();
}

std::string formatAllocCsv(const std::vector<AllocBenchResult>& results) {
    std::ostringstream s;
    s << "strategy,spus,block_size,gpu,jobs_per_frame,frames,reps,budget_bytes,block_count,peak_bytes,mem_mean_bytes,"
         "mem_max_bytes,stall_mean_us,stall_max_us,spu_stall_us,ppu_wait_us,starvation_pct,latency_mean_frames,latency_max_frames,"
         "claim_ns_median,claim_ns_p99,timer_ns,timer_ticks_per_ns,frames_per_s,claims,list_failures,faults,peak_vs_double,stall_vs_double\n";
    for (const AllocBenchResult& r : results) {
        s << r.strategy << ',' << r.spus << ',' << r.blockBytes << ',' << r.gpu << ',' << r.jobsPerFrame << ',' << r.frames
          << ',' << r.repetitions << ',' << r.budgetBytes << ',' << r.blockCount << ',' << fmt(r.peakBytes, 0) << ','
          << fmt(r.memMeanBytes, 0) << ',' << fmt(r.memMaxBytes, 0) << ',' << fmt(r.stallMeanUs, 3) << ','
          << fmt(r.stallMaxUs, 3) << ',' << fmt(r.spuStallUs, 3) << ',' << fmt(r.ppuWaitUs, 3) << ','
          << fmt(r.starvationPct, 3) << ',' << fmt(r.latencyMeanFrames, 3) << ','
          << fmt(r.latencyMaxFrames, 0) << ',' << fmt(r.claimNsMedian, 0) << ',' << fmt(r.claimNsP99, 0) << ','
          << fmt(r.timerNs, 1) << ',' << fmt(r.timerTicksPerNs, 4) << ',' << fmt(r.framesPerS, 1) << ',' << r.claims << ',' << r.listFailures << ',' << r.faults
          << ',' << fmt(r.peakVsDouble, 4) << ',' << fmt(r.stallVsDouble, 4) << '\n';
    }
    return s.str();
}

cf::Status runAllocBenchCommand(const AllocBenchCommand& command, std::ostream& out) {
    const AllocBenchOptions& o = command.options;
    for (int s : o.spus)
        if (s < 1 || s > 6) return usage("--spus", "bad SPU count", std::to_string(s) + " is outside 1..6");
    for (uint32_t b : o.blockSizes)
        if (b < 512 || b > (1u << 20) || b % 16 != 0)
            return usage("--block-size", "bad block size", std::to_string(b) + " must be a multiple of 16 in 512..1048576 bytes");
    for (const std::string& s : o.strategies)
        if (!alloc::parseStrategy(s)) return usage("--strategy", "unknown strategy", "'" + s + "' (blocks, ring, double)");
    if (o.gpu != "model" && o.gpu != "fast") return usage("--gpu", "unknown GPU mode", "'" + o.gpu + "' (model, fast)");
    if (o.frames > 1'000'000) return usage("--frames", "bad frame count", "at most 1000000");
    if (o.repetitions < 0 || o.repetitions > 100) return usage("--reps", "bad repetition count", "must be in 1..100");
    if (o.poolBytes < 1024) return usage("--pool", "bad pool size", "at least 1024 bytes");
    if (o.jobsPerFrame < 1 || o.jobsPerFrame > 1024) return usage("--jobs", "bad job count", "must be in 1..1024");

    // Refuse --plot before the run when it cannot be drawn; the bench itself needs no Python.
    if (!command.plotPath.empty()) {
        if (!std::filesystem::exists(plotScript()))
            return usage("--plot", "cannot plot", "the script " + plotScript().string() + " is missing");
        const std::string probe = std::string(kPython) + " -c 'import matplotlib' >/dev/null 2>&1";
        if (std::system(probe.c_str()) != 0)
            return usage("--plot", "cannot plot",
                         std::string(kPython) + " has no matplotlib (install Debian's python3-matplotlib: tools/setup does)");
    }
    // Open the CSV first: a bad path should not cost a whole run.
    std::ofstream csv;
    if (!command.csvPath.empty()) {
        csv.open(command.csvPath, std::ios::binary | std::ios::trunc);
        if (!csv) return cf::Error{"cannot write CSV", command.csvPath, std::strerror(errno)};
    }

    const std::vector<AllocBenchResult> results = runAllocBench(o);
    out << (command.json ? formatAllocJsonLines(results) : formatAllocTable(results));
    out.flush();
    if (csv.is_open()) {
        csv << formatAllocCsv(results);
        if (!csv.flush()) return cf::Error{"cannot write CSV", command.csvPath, std::strerror(errno)};
    }
    if (!command.plotPath.empty()) {
        // The script reads the CSV: write a private copy when --csv was not given.
        std::filesystem::path data = command.csvPath;
        bool temporary = false;
        if (data.empty()) {
            data = std::filesystem::temp_directory_path() / ("cellframe-bench-alloc-" + std::to_string(::getpid()) + ".csv");
            std::ofstream t(data, std::ios::binary | std::ios::trunc);
            t << formatAllocCsv(results);
            if (!t.flush()) return cf::Error{"cannot write plot data", data.string(), std::strerror(errno)};
            temporary = true;
        }
        const std::string cmd = std::string(kPython) + " " + shellQuote(plotScript().string()) + " " +
                                shellQuote(data.string()) + " " + shellQuote(command.plotPath);
        const int rc = std::system(cmd.c_str());
        if (temporary) std::filesystem::remove(data);
        if (rc != 0) return cf::Error{"cannot draw plot", command.plotPath, "the plotting script failed (see above)"};
    }
    return {};
}

}  // namespace cf::bench
