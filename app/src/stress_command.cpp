#include "app/stress_command.h"

#include <cstdio>
#include <sstream>

#include "renderer/scene_spec.h"
#include "display/labels.h"
#include "renderer/frame_stress.h"

namespace cf::app {

namespace {

Error usage(std::string where, std::string why) { return Error{"bad option", std::move(where), std::move(why), ExitCode::kUsage}; }

// The options both workloads share.
Status checkCommon(const StressOptions& o, uint32_t blocks, uint32_t blockSize, uint32_t minBlockSize) {
    if (!(o.seconds > 0) || o.seconds > 86400) return usage("--seconds", "must be in (0, 86400]");
    if (o.spus < 1 || o.spus > 6) return usage("--spus", "bad SPU count: " + std::to_string(o.spus) + " is outside 1..6");
    if (!alloc::parseStrategy(o.allocator)) return usage("--allocator", "unknown allocator '" + o.allocator + "' (blocks, ring, double)");
    if (blocks < 2 || blocks > display::labels::kMaxBlocks)
        return usage("--blocks", std::to_string(blocks) + " is outside 2.." + std::to_string(display::labels::kMaxBlocks) +
                                     " (each block needs its own user label)");
    if (blockSize < minBlockSize || blockSize > (1u << 20) || blockSize % 16 != 0)
        return usage("--block-size", std::to_string(blockSize) + " must be a multiple of 16 in " + std::to_string(minBlockSize) +
                                         "..1048576 bytes");
    const auto inj = alloc::parseInjection(o.inject);
    if (!inj) return usage("--inject", "unknown injection '" + o.inject + "' (none, early-free, skip-fence, reuse-unfenced)");
    if (*inj != alloc::Injection::kNone && o.allocator != "blocks")
        return usage("--inject", "the injections are bugs of the fenced blocks: use --allocator blocks");
    return {};
}

std::string violationsText(const std::vector<alloc::Violation>& v, size_t n) {
    std::string s;
    for (size_t i = 0; i < v.size() && i < n; ++i) s += "    " + v[i].describe() + "\n";
    return s;
}

int runSyntheticStress(const StressOptions& o, std::ostream& out, std::ostream& err) {
    auto cfg = stressConfig(o);
    if (!cfg) {
        err << "cellframe: error: " << cfg.error().message() << "\n";
        return static_cast<int>(ExitCode::kUsage);
    }
    const display::testing::SyntheticResult r = display::testing::runSynthetic(*cfg);
    const display::ChainedResult& run = r.run;
    if (o.json) {
        nlohmann::json j;
        j["workload"] = "synthetic";
        j["blocks_claimed"] = run.alloc.claims;
        j["blocks_reused"] = run.alloc.reuses;
        j["violations"] = r.reuse.violations;
        j["faults"] = run.faults;
        j["seconds"] = run.seconds;
        j["frames"] = run.frames;
        j["spus"] = o.spus;
        j["allocator"] = o.allocator;
        j["blocks"] = cfg->runner.alloc.blockCount;
        j["block_size"] = cfg->runner.alloc.blockBytes;
        j["seed"] = o.seed;
        j["inject"] = o.inject;
        j["blocks_read_by_rsx"] = r.reuse.chunksRead;
        j["reads_checked"] = r.reuse.readsChecked;
        j["stall_ns"] = run.alloc.stallNs;
        j["max_stall_ns"] = run.alloc.maxStallNs;
        j["starvation_ns"] = run.starvationNs;
        j["list_failures"] = run.listFailures;
        j["fault"] = run.faultMessage.empty() ? nlohmann::json(nullptr) : nlohmann::json(run.faultMessage);
        nlohmann::json v = nlohmann::json::array();
        for (size_t i = 0; i < r.reuse.first.size() && i < 8; ++i) v.push_back(r.reuse.first[i].describe());
        j["first_violations"] = v;
        out << j.dump(2) << "\n";
    } else {
        std::ostringstream s;
        s << "stress: synthetic workload, " << o.spus << " SPUs, " << o.allocator << " (" << cfg->runner.alloc.blockCount
          << " blocks of " << cfg->runner.alloc.blockBytes << " bytes), seed " << o.seed << ", inject " << o.inject << "\n";
        s << "  frames          " << run.frames << " in " << run.seconds << " s\n";
        s << "  blocks claimed  " << run.alloc.claims << "\n";
        s << "  blocks reused   " << run.alloc.reuses << "\n";
        s << "  blocks read     " << r.reuse.chunksRead << " (by the RSX, as the checker saw it)\n";
        s << "  claim stalls    " << run.alloc.stallNs / 1000000.0 << " ms (longest " << run.alloc.maxStallNs / 1000.0 << " us)\n";
        s << "  RSX starvation  " << run.starvationNs / 1000000.0 << " ms\n";
        s << "  violations      " << r.reuse.violations << "\n" << violationsText(r.reuse.first, 3);
        s << "  faults          " << run.faults << (run.faultMessage.empty() ? "" : " (" + run.faultMessage + ")") << "\n";
        if (run.listFailures) s << "  lists dropped   " << run.listFailures << " (" << run.firstListFailure << ")\n";
        out << s.str();
    }
    out.flush();
    if (r.reuse.violations > 0) {
        err << "cellframe: stress: " << r.reuse.violations << " violations; first: "
            << (r.reuse.first.empty() ? "?" : r.reuse.first[0].describe()) << "\n";
        return static_cast<int>(ExitCode::kCheckFailed);
    }
    if (run.faults > 0) {
        err << "cellframe: RSX fault: " << run.faultMessage << "\n";
        return static_cast<int>(ExitCode::kGpuFault);
    }
    if (run.listFailures > 0) {
        err << "cellframe: stress: " << run.listFailures << " lists failed; first: " << run.firstListFailure << "\n";
        return static_cast<int>(ExitCode::kCheckFailed);
    }
    return 0;
}

int runFrameStress(const StressOptions& o, std::ostream& out, std::ostream& err) {
    auto fail = [&](const Error& e) {
        err << "cellframe stress: " << e.message() << "\n";
        return static_cast<int>(e.code);
    };
    const uint32_t blocks = o.blocks ? o.blocks : display::labels::kMaxBlocks;
    const uint32_t blockSize = o.blockSize ? o.blockSize : 4096;
    if (Status s = checkCommon(o, blocks, blockSize, render::kMinBlockBytes); !s) return fail(s.error());
    auto size = render::parseSize(o.size);
    if (!size) return fail(size.error());
    auto scene = render::loadScene(o.scene, o.detail);
    if (!scene) return fail(scene.error());
    auto camera = render::chooseCamera(*scene, o.camera);
    if (!camera) return fail(camera.error());

    render::FrameStressOptions fo;
    fo.render.width = size->first;
    fo.render.height = size->second;
    fo.render.msaa = o.msaa;
    fo.render.spus = o.spus;
    fo.render.allocator = *alloc::parseStrategy(o.allocator);
    fo.render.blockCount = blocks;
    fo.render.blockBytes = blockSize;
    fo.render.inject = *alloc::parseInjection(o.inject);
    fo.seconds = o.seconds;
    fo.seed = o.seed;
    const render::FrameStressResult r = render::runFrameStress(*scene, *camera, fo);
    if (r.failed && r.error.code != ExitCode::kCheckFailed && r.error.code != ExitCode::kGpuFault) return fail(r.error);
    const uint64_t violations = r.violations + r.differingFrames;
    if (o.json) {
        nlohmann::json j;
        j["workload"] = "frame";
        j["scene"] = scene->source;
        j["size"] = {size->first, size->second};
        j["blocks_claimed"] = r.blocksClaimed;
        j["blocks_reused"] = r.blocksReused;
        j["blocks_checked"] = r.claimsChecked;
        j["reads_checked"] = r.readsChecked;
        j["violations"] = violations;
        j["reuse_violations"] = r.violations;
        j["differing_frames"] = r.differingFrames;
        j["faults"] = r.failed && r.error.code == ExitCode::kGpuFault ? 1 : 0;
        j["seconds"] = r.seconds;
        j["frames"] = r.frames;
        j["spus"] = o.spus;
        j["allocator"] = o.allocator;
        j["blocks"] = blocks;
        j["block_size"] = blockSize;
        j["seed"] = o.seed;
        j["inject"] = o.inject;
        char hash[20];
        std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(r.firstImageHash));
        j["image_hash"] = r.frames ? nlohmann::json(hash) : nlohmann::json(nullptr);
        j["first_difference"] = r.firstDifference.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.firstDifference);
        j["error"] = r.failed ? nlohmann::json(r.error.message()) : nlohmann::json(nullptr);
        out << j.dump(2) << "\n";
    } else {
        out << "stress: frame workload (" << scene->source << ", " << size->first << "x" << size->second << "), " << o.spus
            << " SPUs, " << o.allocator << " (" << blocks << " blocks of " << blockSize << " bytes), seed " << o.seed << ", inject "
            << o.inject << "\n";
        out << "  frames           " << r.frames << " in " << r.seconds << " s\n";
        out << "  blocks claimed   " << r.blocksClaimed << " (reused " << r.blocksReused << ")\n";
        out << "  checked          " << r.claimsChecked << " claims, " << r.readsChecked << " back-end reads\n";
        out << "  violations       " << r.violations << "\n";
        out << "  differing frames " << r.differingFrames << (r.firstDifference.empty() ? "" : " (" + r.firstDifference + ")") << "\n";
        if (r.failed) out << "  stopped by       " << r.error.message() << "\n";
    }
    out.flush();
    if (r.failed && r.error.code == ExitCode::kCheckFailed) return fail(r.error);
    if (violations > 0) {
        err << "cellframe stress: " << r.differingFrames << " frames differ from the first"
            << (r.firstDifference.empty() ? "" : ": " + r.firstDifference) << "\n";
        return static_cast<int>(ExitCode::kCheckFailed);
    }
    if (r.failed) return fail(r.error);
    return 0;
}

}  // namespace

Result<display::testing::SyntheticRun> stressConfig(const StressOptions& o) {
    const uint32_t blocks = o.blocks ? o.blocks : 16;
    const uint32_t blockSize = o.blockSize ? o.blockSize : 1024;
    if (Status s = checkCommon(o, blocks, blockSize, 512); !s) return s.error();
    display::testing::SyntheticRun c;
    c.runner.spus = o.spus;
    c.runner.alloc.kind = *alloc::parseStrategy(o.allocator);
    c.runner.alloc.blockBytes = blockSize;
    c.runner.alloc.blockCount = blocks;
    c.runner.alloc.regionBytes = o.allocator == "blocks" ? 0 : size_t{1} << 20;
    c.runner.alloc.poison = true;
    c.runner.alloc.inject = *alloc::parseInjection(o.inject);
    c.runner.alloc.injectEvery = 4;
    c.runner.checkReuse = true;
    c.runner.noise = {o.seed, 40, 40, 4};
    c.runner.watchdogMs = 2000;
    c.runner.localMemoryBytes = size_t{1} << 20;
    c.workload.jobsPerFrame = 24;
    c.workload.minGroups = 1;
    c.workload.maxGroups = 12;
    c.workload.seed = o.seed;
    c.seconds = o.seconds;
    return c;
}

int runStress(const StressOptions& o, std::ostream& out, std::ostream& err) {
    if (o.workload == "synthetic") return runSyntheticStress(o, out, err);
    if (o.workload == "frame") return runFrameStress(o, out, err);
    err << "cellframe: error: --workload: unknown workload '" << o.workload << "' (synthetic, frame)\n";
    return static_cast<int>(ExitCode::kUsage);
}

}  // namespace cf::app
