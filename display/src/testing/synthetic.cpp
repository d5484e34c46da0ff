#include "display/testing/synthetic.h"

#include <algorithm>
#include <bit>

#include "cmdbuf/args.h"
#include "cmdbuf/gcm.h"
#include "common/check.h"
#include "display/testing/rng.h"

namespace cf::display::testing {

namespace {

namespace args = cmdbuf::args;


Status writeSubList(alloc::SubListWriter& w, const SyntheticWorkload& wl, uint64_t frame, uint32_t slot) {
    Rng rng{mix(wl.seed ^ mix(frame * wl.jobsPerFrame + slot + 1))};
    const uint32_t groups = wl.minGroups + rng.below(wl.maxGroups - wl.minGroups + 1);
    uint32_t values[32];
    for (uint32_t g = 0; g < groups; ++g) {
        // No budgets: each command chains to the next chunk when it does not fit (per packet).
        cmdbuf::CommandWriter& c = w.writer();
        bool ok;
        if (rng.below(4) != 0) {
            const uint32_t n = 1 + rng.below(32);
            for (uint32_t i = 0; i < n; ++i) values[i] = std::bit_cast<uint32_t>(static_cast<float>(rng.below(1 << 20)) / 1024.0f);
            ok = cmdbuf::gcm::setTransformConstants(c, (slot * 8 + g) % 400, std::span<const uint32_t>(values, n));
        } else {
            const float lo = static_cast<float>(rng.below(1000)) / 1000.0f;
            ok = c.put(args::NV4097_SET_DEPTH_BOUNDS_MIN{lo}) && c.put(args::NV4097_SET_DEPTH_BOUNDS_MAX{std::min(1.0f, lo + 0.25f)});
        }
        if (!ok) return w.result(ok);
    }
    return {};
}

}  // namespace

std::vector<ListJob> syntheticFrame(const SyntheticWorkload& wl, uint64_t frame) {
    std::vector<ListJob> jobs;
    jobs.reserve(wl.jobsPerFrame);
    for (uint32_t slot = 0; slot < wl.jobsPerFrame; ++slot)
        jobs.push_back({"display list", [wl, frame, slot](alloc::SubListWriter& w, int) { return writeSubList(w, wl, frame, slot); }});
    return jobs;
}

SyntheticResult runSynthetic(const SyntheticRun& c) {
    CHECK(c.workload.jobsPerFrame >= 1);
    CHECK(c.workload.minGroups >= 1 && c.workload.minGroups <= c.workload.maxGroups);
    DisplayRunner runner(c.runner);
    SyntheticResult r;
    r.run = runner.runChained(c.frames, c.seconds, [&](uint64_t frame) { return syntheticFrame(c.workload, frame); });
    r.reuse = runner.reuseReport();
    r.streamHash = runner.streamHash();
    r.streamCommands = runner.streamCommands();
    return r;
}

}  // namespace cf::display::testing
