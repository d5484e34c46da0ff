// The whole protocol: SPU jobs, the emulated RSX consuming concurrently, the checker.
#include <gtest/gtest.h>

#include "app/frame_driver.h"
#include "app/stress_command.h"

namespace cf::app {
namespace {

FrameRunConfig frames(alloc::StrategyKind kind, int spus, uint64_t timingSeed, uint32_t delayUs) {
    FrameRunConfig c;
    c.alloc.kind = kind;
    c.alloc.blockBytes = 1024;
    c.alloc.blockCount = 24;
    c.alloc.regionBytes = size_t{1} << 20;
    c.spus = spus;
    c.jobsPerFrame = 12;
    c.minGroups = 1;
    c.maxGroups = 16;
    c.seed = 7;
    c.timingSeed = timingSeed;
    c.frames = 6;
    c.maxJobDelayUs = delayUs;
    c.maxRsxDelayUs = delayUs;
    c.hashStream = true;
    c.checker = kind == alloc::StrategyKind::kFencedBlocks;
    return c;
}

TEST(FrameDriver, CommandStreamIsIdenticalForAnySpuCountAndTiming) {
    const FrameRunResult ref = runFrames(frames(alloc::StrategyKind::kFencedBlocks, 1, 1, 0));
    ASSERT_EQ(ref.faults, 0u) << ref.faultMessage;
    ASSERT_EQ(ref.listFailures, 0u);
    ASSERT_EQ(ref.frames, 6u);
    ASSERT_GT(ref.streamCommands, 100u);
    for (int spus : {2, 3, 6})
        for (uint64_t t : {2u, 3u}) {
            const FrameRunResult r = runFrames(frames(alloc::StrategyKind::kFencedBlocks, spus, t, 30));
            EXPECT_EQ(r.faults, 0u) << r.faultMessage;
            EXPECT_EQ(r.violations, 0u);
            EXPECT_EQ(r.streamCommands, ref.streamCommands) << spus << " SPUs";
            EXPECT_EQ(r.streamHash, ref.streamHash) << spus << " SPUs, timing seed " << t;
        }
    // The same frames through the other strategies execute the same commands.
    for (auto k : {alloc::StrategyKind::kRing, alloc::StrategyKind::kDoubleBuffer}) {
        const FrameRunResult r = runFrames(frames(k, 6, 4, 20));
        EXPECT_EQ(r.faults, 0u) << r.faultMessage;
        EXPECT_EQ(r.listFailures, 0u) << r.firstListFailure;
        EXPECT_EQ(r.streamHash, ref.streamHash) << alloc::strategyName(k);
    }
    // And the hash does see the content: another seed differs.
    FrameRunConfig other = frames(alloc::StrategyKind::kFencedBlocks, 2, 1, 0);
    other.seed = 8;
    EXPECT_NE(runFrames(other).streamHash, ref.streamHash);
}

TEST(FrameDriver, BlocksAreReusedUnderPressureWithoutViolations) {
    FrameRunConfig c = frames(alloc::StrategyKind::kFencedBlocks, 6, 5, 20);
    c.alloc.blockCount = 6;
    c.frames = 20;
    c.alloc.poison = true;
    const FrameRunResult r = runFrames(c);
    EXPECT_EQ(r.faults, 0u) << r.faultMessage;
    EXPECT_EQ(r.violations, 0u);
    EXPECT_GT(r.alloc.reuses, 100u);
    EXPECT_EQ(r.blocksRead, r.alloc.claims);  // every claimed block was read once by the RSX
}

StressOptions brief(const char* inject) {
    StressOptions o;
    o.seconds = 0.5;
    o.blocks = 8;
    o.inject = inject;
    return o;
}

TEST(Stress, NoInjectionHasNoViolations) {
    auto cfg = stressConfig(brief("none"));
    ASSERT_TRUE(cfg.ok());
    const FrameRunResult r = runFrames(*cfg);
    EXPECT_EQ(r.violations, 0u) << (r.firstViolations.empty() ? "" : r.firstViolations[0].describe());
    EXPECT_EQ(r.faults, 0u) << r.faultMessage;
    EXPECT_GT(r.alloc.reuses, 0u);
}

class StressInjection : public ::testing::Test {
protected:
    void expectCaught(const char* inject) {
        uint64_t total = 0;
        for (uint64_t seed = 1; seed <= 3 && total == 0; ++seed) {
            StressOptions o = brief(inject);
            o.seed = seed;
            auto cfg = stressConfig(o);
            ASSERT_TRUE(cfg.ok());
            const FrameRunResult r = runFrames(*cfg);
            total += r.violations;
            if (r.violations) {
                const alloc::Violation& v = r.firstViolations.at(0);
                EXPECT_LT(v.block, 8u);
                EXPECT_EQ(v.claimIo, 0x100000u + v.block * 1024u);
            }
        }
        EXPECT_GT(total, 0u) << inject << " was not caught";
    }
};

TEST_F(StressInjection, EarlyFreeIsCaught) { expectCaught("early-free"); }
TEST_F(StressInjection, SkipFenceIsCaught) { expectCaught("skip-fence"); }
TEST_F(StressInjection, ReuseUnfencedIsCaught) { expectCaught("reuse-unfenced"); }

TEST(Stress, BadOptionsAreUsageErrors) {
    StressOptions o;
    o.spus = 7;
    auto c = stressConfig(o);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.error().code, ExitCode::kUsage);
    o = StressOptions{};
    o.inject = "sometimes";
    EXPECT_NE(stressConfig(o).error().message().find("unknown injection"), std::string::npos);
}

}  // namespace
}  // namespace cf::app
