#include "app/stress_command.h"

#include <cstdio>
#include <sstream>

#include "allocator/fence.h"

namespace cf::app {

Result<FrameRunConfig> stressConfig(const StressOptions& o) {
    auto usage = [](std::string where, std::string why) { return Error{"bad option", std::move(where), std::move(why), ExitCode::kUsage}; };
    if (!(o.seconds > 0) || o.seconds > 86400) return usage("--seconds", "must be in (0, 86400]");
    if (o.spus < 1 || o.spus > 6) return usage("--spus", "bad SPU count: " + std::to_string(o.spus) + " is outside 1..6");
    const uint32_t maxBlocks = alloc::kLabelCount - 72;
    if (o.blocks < 2 || o.blocks > maxBlocks)
        return usage("--blocks", std::to_string(o.blocks) + " is outside 2.." + std::to_string(maxBlocks) +
                                     " (each block needs its own user label)");
    if (o.blockSize < 512 || o.blockSize > (1u << 20) || o.blockSize % 16 != 0)
        return usage("--block-size", std::to_string(o.blockSize) + " must be a multiple of 16 in 512..1048576 bytes");
    const auto inj = alloc::parseInjection(o.inject);
    if (!inj) return usage("--inject", "unknown injection '" + o.inject + "' (none, early-free, skip-fence, reuse-unfenced)");

    FrameRunConfig c;
    c.alloc.kind = alloc::StrategyKind::kFencedBlocks;
    c.alloc.blockBytes = o.blockSize;
    c.alloc.blockCount = o.blocks;
    c.alloc.poison = true;
    c.alloc.inject = *inj;
    c.alloc.injectEvery = 4;
    c.spus = o.spus;
    c.seed = o.seed;
    c.timingSeed = o.seed;
    c.seconds = o.seconds;
    c.jobsPerFrame = 24;
    c.minGroups = 1;
    c.maxGroups = 12;
    c.maxJobDelayUs = 40;
    c.maxRsxDelayUs = 40;
    c.rsxDelayEvery = 4;
    c.checker = true;
    c.watchdogMs = 1000;
    return c;
}

nlohmann::json stressJson(const StressOptions& o, const FrameRunResult& r) {
    nlohmann::json j;
    j["blocks_claimed"] = r.alloc.claims;
    j["blocks_reused"] = r.alloc.reuses;
    j["violations"] = r.violations;
    j["faults"] = r.faults;
    j["seconds"] = r.seconds;
    j["frames"] = r.frames;
    j["spus"] = o.spus;
    j["blocks"] = o.blocks;
    j["block_size"] = o.blockSize;
    j["seed"] = o.seed;
    j["inject"] = o.inject;
    j["blocks_read_by_rsx"] = r.blocksRead;
    j["stall_ns"] = r.alloc.stallNs;
    j["max_stall_ns"] = r.alloc.maxStallNs;
    j["starvation_ns"] = r.starvationNs;
    j["list_failures"] = r.listFailures;
    j["fault"] = r.faultMessage.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.faultMessage);
    nlohmann::json v = nlohmann::json::array();
    for (size_t i = 0; i < r.firstViolations.size() && i < 8; ++i) v.push_back(r.firstViolations[i].describe());
    j["first_violations"] = v;
    return j;
}

std::string formatStressSummary(const StressOptions& o, const FrameRunResult& r) {
    std::ostringstream s;
    s << "stress: " << o.spus << " SPUs, " << o.blocks << " blocks of " << o.blockSize << " bytes, seed " << o.seed
      << ", inject " << o.inject << "\n";
    s << "  frames          " << r.frames << " in " << r.seconds << " s\n";
    s << "  blocks claimed  " << r.alloc.claims << "\n";
    s << "  blocks reused   " << r.alloc.reuses << "\n";
    s << "  blocks read     " << r.blocksRead << " (by the RSX, as the checker saw it)\n";
    s << "  claim stalls    " << r.alloc.stallNs / 1000000.0 << " ms (longest " << r.alloc.maxStallNs / 1000.0 << " us)\n";
    s << "  RSX starvation  " << r.starvationNs / 1000000.0 << " ms\n";
    s << "  violations      " << r.violations << "\n";
    for (size_t i = 0; i < r.firstViolations.size() && i < 3; ++i) s << "    " << r.firstViolations[i].describe() << "\n";
    s << "  faults          " << r.faults << (r.faultMessage.empty() ? "" : " (" + r.faultMessage + ")") << "\n";
    if (r.listFailures) s << "  lists dropped   " << r.listFailures << " (" << r.firstListFailure << ")\n";
    return s.str();
}

int runStress(const StressOptions& o, std::ostream& out) {
    auto cfg = stressConfig(o);
    if (!cfg) {
        std::fprintf(stderr, "cellframe: error: %s\n", cfg.error().message().c_str());
        return static_cast<int>(ExitCode::kUsage);
    }
    const FrameRunResult r = runFrames(*cfg);
    out << (o.json ? stressJson(o, r).dump(2) + "\n" : formatStressSummary(o, r));
    out.flush();
    if (r.violations > 0) {
        std::fprintf(stderr, "cellframe: stress: %llu violations; first: %s\n",
                     static_cast<unsigned long long>(r.violations),
                     r.firstViolations.empty() ? "?" : r.firstViolations[0].describe().c_str());
        return static_cast<int>(ExitCode::kCheckFailed);
    }
    if (r.faults > 0) {
        std::fprintf(stderr, "cellframe: RSX fault: %s\n", r.faultMessage.c_str());
        return static_cast<int>(ExitCode::kGpuFault);
    }
    return 0;
}

}  // namespace cf::app
