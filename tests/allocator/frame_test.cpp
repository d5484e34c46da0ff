// The whole protocol on the synthetic workload: SPU jobs, the display-list runner, the emulated
// RSX consuming concurrently, the checker; and `cellframe stress`'s configuration.
#include <gtest/gtest.h>

#include "app/stress_command.h"
#include "display/testing/synthetic.h"

namespace cf {
namespace {

using display::testing::runSynthetic;
using display::testing::SyntheticResult;
using display::testing::SyntheticRun;

SyntheticRun frames(alloc::StrategyKind kind, int spus, uint64_t timingSeed, uint32_t delayUs) {
    SyntheticRun c;
    c.runner.alloc.kind = kind;
    c.runner.alloc.blockBytes = 1024;
    c.runner.alloc.blockCount = 24;
    c.runner.alloc.regionBytes = kind == alloc::StrategyKind::kFencedBlocks ? 0 : size_t{1} << 20;
    c.runner.spus = spus;
    c.runner.localMemoryBytes = size_t{1} << 20;
    c.runner.noise = {timingSeed, delayUs, delayUs, 4};
    c.runner.hashStream = true;
    c.runner.checkReuse = true;
    c.runner.watchdogMs = 5000;
    c.workload.jobsPerFrame = 12;
    c.workload.minGroups = 1;
    c.workload.maxGroups = 16;
    c.workload.seed = 7;
    c.frames = 6;
    return c;
}

TEST(DisplayRunner, CommandStreamIsIdenticalForAnySpuCountTimingAndStrategy) {
    const SyntheticResult ref = runSynthetic(frames(alloc::StrategyKind::kFencedBlocks, 1, 1, 0));
    ASSERT_EQ(ref.run.faults, 0u) << ref.run.faultMessage;
    ASSERT_EQ(ref.run.listFailures, 0u) << ref.run.firstListFailure;
    ASSERT_EQ(ref.run.frames, 6u);
    ASSERT_GT(ref.streamCommands, 100u);
    for (int spus : {2, 3, 6})
        for (uint64_t t : {2u, 3u}) {
            const SyntheticResult r = runSynthetic(frames(alloc::StrategyKind::kFencedBlocks, spus, t, 30));
            EXPECT_EQ(r.run.faults, 0u) << r.run.faultMessage;
            EXPECT_EQ(r.reuse.violations, 0u);
            EXPECT_EQ(r.streamCommands, ref.streamCommands) << spus << " SPUs";
            EXPECT_EQ(r.streamHash, ref.streamHash) << spus << " SPUs, timing seed " << t;
        }
    // The same frames through the other strategies execute the same commands, checked too.
    for (auto k : {alloc::StrategyKind::kRing, alloc::StrategyKind::kDoubleBuffer}) {
        const SyntheticResult r = runSynthetic(frames(k, 6, 4, 20));
        EXPECT_EQ(r.run.faults, 0u) << r.run.faultMessage;
        EXPECT_EQ(r.run.listFailures, 0u) << r.run.firstListFailure;
        EXPECT_EQ(r.reuse.violations, 0u) << (r.reuse.first.empty() ? "" : r.reuse.first[0].describe());
        EXPECT_GT(r.reuse.claimsChecked, 0u);
        EXPECT_EQ(r.streamHash, ref.streamHash) << alloc::strategyName(k);
    }
    // And the hash does see the content: another seed differs.
    SyntheticRun other = frames(alloc::StrategyKind::kFencedBlocks, 2, 1, 0);
    other.workload.seed = 8;
    EXPECT_NE(runSynthetic(other).streamHash, ref.streamHash);
}

// The synthetic lists write commands with no budgets: every command chains per packet when it
// does not fit. Where the chunk boundaries fall (the block size) changes nothing the RSX
// executes, and the checker sees no reuse of memory the RSX could still read.
TEST(DisplayRunner, PerPacketChainingIsInvisibleToTheRsxAndSafeUnderTheChecker) {
    const SyntheticResult ref = runSynthetic(frames(alloc::StrategyKind::kFencedBlocks, 3, 1, 0));
    ASSERT_EQ(ref.run.faults, 0u) << ref.run.faultMessage;
    for (uint32_t blockBytes : {192u, 256u, 384u}) {
        SyntheticRun c = frames(alloc::StrategyKind::kFencedBlocks, 3, 6, 20);
        c.runner.alloc.blockBytes = blockBytes;
        const SyntheticResult r = runSynthetic(c);
        EXPECT_EQ(r.run.faults, 0u) << r.run.faultMessage;
        EXPECT_EQ(r.run.listFailures, 0u) << r.run.firstListFailure;
        EXPECT_EQ(r.reuse.violations, 0u) << (r.reuse.first.empty() ? "" : r.reuse.first[0].describe());
        EXPECT_GT(r.run.alloc.claims, ref.run.alloc.claims) << "smaller blocks chain more often";
        EXPECT_EQ(r.streamCommands, ref.streamCommands) << blockBytes;
        EXPECT_EQ(r.streamHash, ref.streamHash) << "block of " << blockBytes << " bytes";
    }
}

TEST(DisplayRunner, BlocksAreReusedUnderPressureWithoutViolations) {
    SyntheticRun c = frames(alloc::StrategyKind::kFencedBlocks, 6, 5, 20);
    c.runner.alloc.blockCount = 6;
    c.runner.alloc.poison = true;
    c.frames = 20;
    const SyntheticResult r = runSynthetic(c);
    EXPECT_EQ(r.run.faults, 0u) << r.run.faultMessage;
    EXPECT_EQ(r.reuse.violations, 0u);
    EXPECT_GT(r.run.alloc.reuses, 100u);
    EXPECT_EQ(r.reuse.chunksRead, r.run.alloc.claims);  // every claimed chunk was entered once by the RSX
}

// The guarantee of progress: two or three blocks, and sub-lists many times longer than the whole
// pool, never deadlock (before, the PPU's window was a heuristic and such runs hung).
TEST(DisplayRunner, TwoOrThreeBlocksAndListsLongerThanThePoolMakeProgress) {
    for (uint32_t blocks : {2u, 3u}) {
        SyntheticRun c = frames(alloc::StrategyKind::kFencedBlocks, 6, 9, 20);
        c.runner.alloc.blockBytes = 512;
        c.runner.alloc.blockCount = blocks;
        c.runner.alloc.poison = true;
        c.workload.minGroups = 40;
        c.workload.maxGroups = 120;  // up to ~4.7 KB a list: up to 9 blocks of 512 bytes
        c.frames = 8;
        const SyntheticResult r = runSynthetic(c);
        EXPECT_EQ(r.run.faults, 0u) << blocks << " blocks: " << r.run.faultMessage;
        EXPECT_EQ(r.run.listFailures, 0u) << blocks << " blocks: " << r.run.firstListFailure;
        EXPECT_EQ(r.reuse.violations, 0u) << blocks << " blocks";
        EXPECT_EQ(r.run.frames, 8u);
        EXPECT_GT(r.run.alloc.claims, uint64_t{blocks} * 50);
    }
}

app::StressOptions brief(const char* inject) {
    app::StressOptions o;
    o.seconds = 0.5;
    o.blocks = 8;
    o.inject = inject;
    return o;
}

TEST(Stress, NoInjectionHasNoViolations) {
    auto cfg = app::stressConfig(brief("none"));
    ASSERT_TRUE(cfg.ok());
    const SyntheticResult r = runSynthetic(*cfg);
    EXPECT_EQ(r.reuse.violations, 0u) << (r.reuse.first.empty() ? "" : r.reuse.first[0].describe());
    EXPECT_EQ(r.run.faults, 0u) << r.run.faultMessage;
    EXPECT_GT(r.run.alloc.reuses, 0u);
}

class StressInjection : public ::testing::Test {
protected:
    void expectCaught(const char* inject) {
        uint64_t total = 0;
        for (uint64_t seed = 1; seed <= 3 && total == 0; ++seed) {
            app::StressOptions o = brief(inject);
            o.seed = seed;
            auto cfg = app::stressConfig(o);
            ASSERT_TRUE(cfg.ok());
            const SyntheticResult r = runSynthetic(*cfg);
            total += r.reuse.violations;
            if (r.reuse.violations) {
                const alloc::Violation& v = r.reuse.first.at(0);
                EXPECT_GE(v.block, 0);
                EXPECT_LT(v.block, 8);
                EXPECT_EQ(v.claimIo, 0x100000u + static_cast<uint32_t>(v.block) * 1024u);
            }
        }
        EXPECT_GT(total, 0u) << inject << " was not caught";
    }
};

TEST_F(StressInjection, EarlyFreeIsCaught) { expectCaught("early-free"); }
TEST_F(StressInjection, SkipFenceIsCaught) { expectCaught("skip-fence"); }
TEST_F(StressInjection, ReuseUnfencedIsCaught) { expectCaught("reuse-unfenced"); }

TEST(Stress, BadOptionsAreUsageErrors) {
    app::StressOptions o;
    o.spus = 7;
    auto c = app::stressConfig(o);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.error().code, ExitCode::kUsage);
    o = app::StressOptions{};
    o.inject = "sometimes";
    EXPECT_NE(app::stressConfig(o).error().message().find("unknown injection"), std::string::npos);
    o = app::StressOptions{};
    o.inject = "early-free";
    o.allocator = "ring";
    EXPECT_NE(app::stressConfig(o).error().message().find("fenced blocks"), std::string::npos);
    o = app::StressOptions{};
    o.blocks = 1;
    EXPECT_NE(app::stressConfig(o).error().message().find("--blocks"), std::string::npos);
}

}  // namespace
}  // namespace cf
