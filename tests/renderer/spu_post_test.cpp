// Film grain on the RSX and on the SPUs (docs/RENDERER.md "Post chain: film grain on the SPUs"):
// both give the same bits for any SPU count and allocator; grain off (or strength 0) leaves the
// image as the tone map wrote it, and grain changes only what it should; the noise follows the
// seed and the frame; the handoff shows in the trace; and the runner's handoff jobs end a stuck or
// failed handshake with an error, not a hang.
#include <chrono>
#include <cstring>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "cmdbuf/args.h"
#include "cmdbuf/gcm.h"
#include "display/labels.h"
#include "display/runner.h"
#include "renderer/frame.h"
#include "support/effects.h"
#include "support/png.h"
#include "support/reduced_street.h"

using namespace cf;
using namespace cf::render;

namespace {

const Scene& street() { return cf::render::testing::reducedStreet(); }

FrameResult renderFrame(const RenderOptions& o, uint64_t frame = 0) {
    auto r = FrameRenderer::create(street(), o);
    EXPECT_TRUE(r) << (r ? "" : r.error().message());
    if (!r) return {};
    auto f = (*r)->render(frame, street().cameras[0]);
    EXPECT_TRUE(f) << (f ? "" : f.error().message());
    return f ? *f : FrameResult{};
}

RenderOptions grainOn(RenderOptions::GrainOn on) {
    RenderOptions o = cf::render::testing::smallFrame();
    o.grainOn = on;
    return o;
}

// The tone map's luminance in grain.h's weights.
int luma(const uint8_t* rgba) { return (54 * rgba[0] + 183 * rgba[1] + 19 * rgba[2] + 128) >> 8; }

}  // namespace

TEST(FilmGrain, RsxAndSpuGiveTheSameBitsForAnySpuCountAndAllocator) {
    const FrameResult ref = renderFrame(grainOn(RenderOptions::GrainOn::kRsx));
    ASSERT_FALSE(ref.images.ldr.empty());
    EXPECT_FALSE(ref.stats.grain.spu);
    for (auto kind : {alloc::StrategyKind::kFencedBlocks, alloc::StrategyKind::kRing, alloc::StrategyKind::kDoubleBuffer})
        for (int spus : {1, 6})
            for (auto on : {RenderOptions::GrainOn::kRsx, RenderOptions::GrainOn::kSpu}) {
                RenderOptions o = grainOn(on);
                o.allocator = kind;
                o.spus = spus;
                const FrameResult f = renderFrame(o);
                const char* where = on == RenderOptions::GrainOn::kSpu ? "spu" : "rsx";
                EXPECT_EQ(f.stats.imageHash, ref.stats.imageHash) << where << ", " << spus << " SPUs, " << alloc::strategyName(kind);
                EXPECT_TRUE(f.images.ldr == ref.images.ldr) << where << ", " << spus << " SPUs, " << alloc::strategyName(kind);
                if (on == RenderOptions::GrainOn::kSpu) {
                    EXPECT_TRUE(f.stats.grain.spu);
                    EXPECT_EQ(f.stats.grain.tiles, (o.height + f.stats.grain.rowsPerTile - 1) / f.stats.grain.rowsPerTile);
                    // Every row in and out once by DMA (rows of whole quadwords).
                    EXPECT_EQ(f.stats.grain.dmaBytes, uint64_t{2} * o.height * ((o.width * 4 + 15) & ~15u));
                }
            }
}

TEST(FilmGrain, RsxAndSpuAgreeAtAnOddSizeAndEveryMsaaMode) {
    // 97 pixels: rows of 388 bytes, not a whole number of quadwords (the DMA moves 400 of the 512-byte pitch).
    for (uint32_t msaa : {1u, 4u}) {
        RenderOptions o = grainOn(RenderOptions::GrainOn::kRsx);
        o.width = 97, o.height = 61, o.msaa = msaa, o.grainStrength = 0.5f;
        const FrameResult rsx = renderFrame(o);
        o.grainOn = RenderOptions::GrainOn::kSpu;
        const FrameResult spu = renderFrame(o);
        ASSERT_FALSE(rsx.images.ldr.empty());
        EXPECT_TRUE(spu.images.ldr == rsx.images.ldr) << msaa << "x MSAA";
    }
}

TEST(FilmGrain, OffOrStrengthZeroLeavesTheToneMappedImageAndGrainChangesOnlyWhatItShould) {
    RenderOptions off = cf::render::testing::smallFrame();
    off.grain = false;
    const FrameResult none = renderFrame(off);
    ASSERT_FALSE(none.images.ldr.empty());
    for (auto on : {RenderOptions::GrainOn::kRsx, RenderOptions::GrainOn::kSpu}) {
        RenderOptions zero = grainOn(on);
        zero.grainStrength = 0.0f;
        const FrameResult z = renderFrame(zero);
        EXPECT_TRUE(z.images.ldr == none.images.ldr) << "strength 0 must leave the tone-mapped image as it is";
    }
    const FrameResult g = renderFrame(grainOn(RenderOptions::GrainOn::kSpu));
    ASSERT_EQ(g.images.ldr.size(), none.images.ldr.size());
    EXPECT_TRUE(g.images.hdr == none.images.hdr) << "frame.exr is the HDR image before the LDR post chain";
    size_t changed = 0, midtones = 0;
    for (size_t i = 0; i < none.images.ldr.size(); i += 4) {
        const uint8_t* a = &none.images.ldr[i];
        const uint8_t* b = &g.images.ldr[i];
        EXPECT_EQ(a[3], b[3]) << "alpha is kept";
        const int y = luma(a);
        // The response is 0 in pure black and white: grain never lifts the black or dims the white.
        if (y == 0 || y == 255) {
            EXPECT_TRUE(std::memcmp(a, b, 3) == 0) << "pixel " << i / 4 << " at luminance " << y;
        }
        // One offset for r, g and b: the channels that were not clamped moved together.
        const int d0 = b[0] - a[0], d1 = b[1] - a[1], d2 = b[2] - a[2];
        if (a[0] > 40 && a[0] < 215 && a[1] > 40 && a[1] < 215 && a[2] > 40 && a[2] < 215) {
            ++midtones;
            EXPECT_TRUE(d0 == d1 && d1 == d2) << "pixel " << i / 4 << ": " << d0 << " " << d1 << " " << d2;
            EXPECT_LE(std::abs(d0), 21) << "strength 0.08 moves a channel at most 0.08 · 254 · 255 / 256 steps";
        }
        changed += std::memcmp(a, b, 3) != 0;
    }
    ASSERT_GT(midtones, 100u);
    EXPECT_GT(changed, midtones / 2) << "grain should show in most mid-tone pixels";
}

TEST(FilmGrain, NoiseFollowsTheSeedAndTheFrame) {
    RenderOptions o = grainOn(RenderOptions::GrainOn::kSpu);
    o.frameSeconds = 0.0;  // every frame at scene time 0: frames differ only by their grain
    auto r = FrameRenderer::create(street(), o);
    ASSERT_TRUE(r) << r.error().message();
    auto a = (*r)->render(0, street().cameras[0]);
    auto again = (*r)->render(0, street().cameras[0]);  // a new handoff ticket, the same frame
    auto next = (*r)->render(1, street().cameras[0]);
    ASSERT_TRUE(a && again && next);
    EXPECT_EQ(a->stats.imageHash, again->stats.imageHash) << "the same seed and frame give the same grain";
    RenderOptions off = o;
    off.grain = false;
    const FrameResult plain0 = renderFrame(off, 0), plain1 = renderFrame(off, 1);
    // A still scene: frame 1 differs from frame 0 only by its grain.
    ASSERT_EQ(plain0.stats.imageHash, plain1.stats.imageHash) << "frame 1 should be frame 0 without its grain";
    EXPECT_NE(next->stats.imageHash, a->stats.imageHash) << "the grain must change from frame to frame";
    RenderOptions seeded = o;
    seeded.grainSeed = 2;
    EXPECT_NE(renderFrame(seeded).stats.imageHash, a->stats.imageHash) << "the grain must follow the seed";
}

TEST(FilmGrain, GoldenImage) {
    // The grain alone among the effects (tests/support/effects.h).
    RenderOptions o = cf::render::testing::withoutEffects(grainOn(RenderOptions::GrainOn::kSpu));
    o.grain = true;
    o.grainStrength = 0.35f;  // strong enough to see in a 160 × 96 image
    const FrameResult f = renderFrame(o);
    ASSERT_FALSE(f.images.ldr.empty());
    const cf::test::Rgba8Image img{f.images.width, f.images.height, f.images.ldr};
    const std::string why = cf::test::checkGolden("grain", img, 2);
    EXPECT_TRUE(why.empty()) << why;
}

TEST(FilmGrain, TraceShowsTheHandoff) {
    TraceRecorder trace;
    trace.setEnabled(true);
    RenderOptions o = grainOn(RenderOptions::GrainOn::kSpu);
    o.trace = &trace;
    const FrameResult f = renderFrame(o);
    ASSERT_FALSE(f.images.ldr.empty());
    const std::string json = trace.toJson();
    for (const std::string& span :
         {"NV3089 blit local -> main " + std::to_string(o.width) + "x" + std::to_string(o.height),
          "grain: wait for label " + std::to_string(display::labels::kGrainCopied), std::string("\"grain tile 0\""),
          "grain: SPUs release label " + std::to_string(display::labels::kGrainDone),
          "SEMAPHORE_ACQUIRE label " + std::to_string(display::labels::kGrainDone),
          "NV3089 blit main -> local " + std::to_string(o.width) + "x" + std::to_string(o.height)})
        EXPECT_NE(json.find(span), std::string::npos) << "the trace has no span '" << span << "'";
}

TEST(FilmGrain, BadOptionsAreErrors) {
    RenderOptions o = cf::render::testing::smallFrame();
    o.grainStrength = 1.5f;
    auto r = FrameRenderer::create(street(), o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ExitCode::kUsage);
    EXPECT_NE(r.error().message().find("--grain-strength"), std::string::npos);
}

// The runner's handoff jobs (display/runner.h `afterLists`) on the modelled RSX: a list that
// releases a label and acquires one an after-list job writes.
namespace {

namespace a = cmdbuf::args;

constexpr uint32_t kCopied = display::labels::kGrainCopied, kDone = display::labels::kGrainDone;

display::RunnerConfig runnerConfig(int spus, uint32_t watchdogMs) {
    display::RunnerConfig c;
    c.spus = spus;
    c.alloc.blockBytes = 1024;
    c.alloc.blockCount = 8;
    c.localMemoryBytes = size_t{1} << 20;
    c.watchdogMs = watchdogMs;
    return c;
}

// Lists that fill the slots before the handshake (so with one SPU the after-list job would take
// the SPU before they ran, were it queued with them), then the RSX's half of a handshake.
std::vector<display::ListJob> handshakeLists(uint32_t ticket) {
    std::vector<display::ListJob> jobs;
    for (int i = 0; i < 8; ++i)
        jobs.push_back({"filler " + std::to_string(i), [](alloc::SubListWriter& w, int) {
                            bool ok = true;
                            for (int k = 0; k < 64 && ok; ++k) ok = w.writer().put(a::NV4097_SET_DEPTH_TEST_ENABLE{.enable = false});
                            return w.result(ok);
                        }});
    jobs.push_back({"handshake", [ticket](alloc::SubListWriter& w, int) {
                        cmdbuf::CommandWriter& c = w.writer();
                        return w.result(cmdbuf::gcm::writeBackEndLabel(c, kCopied * gpu::kLabelStride, gpu::backEndSemaphoreValue(ticket)) &&
                                        c.put(a::NV406E_SEMAPHORE_OFFSET{kDone * gpu::kLabelStride}) &&
                                        c.put(a::NV406E_SEMAPHORE_ACQUIRE{ticket}));
                    }});
    return jobs;
}

struct Handshake {
    gpu::RsxMemory* mem = nullptr;
    uint32_t ticket = 0;
};

}  // namespace

TEST(HandoffJobs, OneSpuWaitingForTheRsxDoesNotDeadlock) {
    for (int spus : {1, 6}) {
        display::DisplayRunner runner(runnerConfig(spus, 5000));
        Handshake h{&runner.rsx().memory(), 0};
        for (uint32_t ticket = 1; ticket <= 3; ++ticket) {
            h.ticket = ticket;
            Handshake* hp = &h;
            const std::vector<jobs::JobDesc> after{{.name = "wait and release", .entry = [hp] {
                                                        while (hp->mem->readLabel(kCopied) != hp->ticket) std::this_thread::yield();
                                                        hp->mem->writeLabel(kDone, hp->ticket);
                                                    }}};
            const auto r = runner.runFrame(handshakeLists(ticket), after);
            ASSERT_TRUE(r) << spus << " SPUs: " << r.error().message();
            EXPECT_EQ(runner.rsx().memory().readLabel(kDone), ticket);
        }
    }
}

TEST(HandoffJobs, AFailedJobStopsTheRsxAtOnceWithItsError) {
    display::DisplayRunner runner(runnerConfig(1, 20000));
    alignas(16) static std::byte buffer[64];
    const std::vector<jobs::JobDesc> after{{.name = "bad DMA",
                                            .entry = [](jobs::JobContext& c) { c.dmaGet(c.scratch().data() + 1, buffer + 1, 32); },
                                            .localStore = {.scratch = 64},
                                            .mode = jobs::ExecMode::kStrict}};
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = runner.runFrame(handshakeLists(1), after);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ExitCode::kGpuFault);
    EXPECT_NE(r.error().message().find("DMA rule"), std::string::npos) << r.error().message();
    EXPECT_LT(s, 10.0) << "the RSX's acquire should be stopped, not left to its 20 s watchdog";
}

TEST(HandoffJobs, AStuckHandshakeEndsInTheWatchdogsError) {
    display::DisplayRunner runner(runnerConfig(1, 300));
    const std::vector<jobs::JobDesc> after{{.name = "never releases", .entry = [] {}}};
    const auto r = runner.runFrame(handshakeLists(1), after);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ExitCode::kGpuFault);
    // The RSX's own fault names the acquire; the runner's backstop, when its wait ends first, the watchdog.
    const std::string m = r.error().message();
    EXPECT_TRUE(m.find("SEMAPHORE_ACQUIRE") != std::string::npos || m.find("watchdog") != std::string::npos) << m;
}
