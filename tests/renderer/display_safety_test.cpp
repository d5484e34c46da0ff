// The product's own frame through the display-list runner with the reuse checker on: no
// violation for any allocator, every injected allocator bug caught, and no deadlock for a pool
// of two blocks or a scene whose lists are many times longer than the pool (docs/ALLOCATOR.md).
#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "renderer/frame.h"
#include "support/quad_mesh.h"
#include "renderer/frame_stress.h"

using namespace cf;
using namespace cf::render;

namespace {

using cf::render::testing::quad;

// `n` small quads in a grid in front of the camera, each with its own material (so each draw has
// its own program descriptor embedded in the display list), and two point lights.
Scene gridScene(uint32_t n) {
    Scene s;
    s.source = "grid";
    const uint32_t side = static_cast<uint32_t>(std::ceil(std::sqrt(static_cast<double>(n))));
    for (uint32_t i = 0; i < n; ++i) {
        Material m;
        m.name = "m" + std::to_string(i);
        m.albedo = glm::vec3(0.2f + 0.6f * static_cast<float>(i % 7) / 7.0f, 0.2f + 0.6f * static_cast<float>(i % 5) / 5.0f, 0.5f);
        m.specPower = 8.0f + static_cast<float>(i % 11);
        m.specIntensity = 0.1f;
        s.materials.push_back(m);
        s.meshes.push_back(quad(0.45f, static_cast<int>(i)));
        Object o;
        o.name = "q" + std::to_string(i);
        o.mesh = static_cast<int>(i);
        const float x = static_cast<float>(i % side) - static_cast<float>(side) / 2.0f;
        const float y = static_cast<float>(i / side) - static_cast<float>(side) / 2.0f;
        o.world = glm::translate(glm::mat4(1), glm::vec3(x, y, -static_cast<float>(side)));
        s.objects.push_back(o);
    }
    for (int k = 0; k < 2; ++k) {
        Light l;
        l.type = LightType::kPoint;
        l.position = glm::vec3(k ? 2.0f : -2.0f, 0.0f, -static_cast<float>(side) + 1.0f);
        l.color = glm::vec3(1.0f, 0.9f, 0.8f);
        l.intensity = 4.0f;
        l.range = static_cast<float>(side) * 0.4f;
        s.lights.push_back(l);
    }
    Camera c;
    c.name = "grid";
    c.yfov = 1.2f;
    c.znear = 0.5f;
    c.zfar = 4.0f * static_cast<float>(side);
    s.cameras = {c};
    return s;
}

RenderOptions options(alloc::StrategyKind kind, int spus, uint32_t blockBytes, uint32_t blocks) {
    RenderOptions o;
    o.width = 64;
    o.height = 48;
    o.msaa = 2;
    o.spus = spus;
    o.rasterThreads = 2;
    o.allocator = kind;
    o.blockBytes = blockBytes;
    o.blockCount = blocks;
    o.watchdogMs = 20000;
    return o;
}

Result<FrameResult> renderOnce(const Scene& s, const RenderOptions& o) {
    auto r = FrameRenderer::create(s, o);
    if (!r) return r.error();
    return (*r)->render(0, s.cameras[0]);
}

// The regression: program descriptors land at the end of one block with the
// draw that reads them in the next. Before the fix, the next block's first command — the fence
// freeing the previous block — let another SPU claim the descriptor's memory before the draw read
// it: the checker reports a back-end read of freed memory in every such frame, and under timing
// noise the frames differ.
TEST(DisplaySafety, TheCheckerFindsNoViolationInTheRealFrameForAnyAllocator) {
    const Scene s = gridScene(300);
    uint64_t hash = 0;
    for (auto kind : {alloc::StrategyKind::kFencedBlocks, alloc::StrategyKind::kRing, alloc::StrategyKind::kDoubleBuffer}) {
        RenderOptions o = options(kind, 6, 4096, 184);
        o.checkReuse = true;
        o.noise = {7, 30, 30, 3};
        auto f = renderOnce(s, o);
        ASSERT_TRUE(f.ok()) << alloc::strategyName(kind) << ": " << f.error().message();
        const FrameStats& st = f->stats;
        EXPECT_TRUE(st.reuseChecked);
        EXPECT_EQ(st.reuseViolations, 0u) << st.firstViolation;
        EXPECT_GT(st.reuseClaimsChecked, 20u);
        EXPECT_GT(st.reuseReadsChecked, 300u);  // every draw's descriptor read was checked
        if (hash == 0) hash = st.imageHash;
        EXPECT_EQ(st.imageHash, hash) << alloc::strategyName(kind);
    }
}

TEST(DisplaySafety, EveryInjectedAllocatorBugIsCaughtInTheRealFrame) {
    const Scene s = gridScene(120);
    for (auto inj : {alloc::Injection::kEarlyFree, alloc::Injection::kSkipFence, alloc::Injection::kReuseUnfenced}) {
        bool caught = false;
        for (uint64_t seed = 1; seed <= 3 && !caught; ++seed) {
            RenderOptions o = options(alloc::StrategyKind::kFencedBlocks, 6, 4096, 8);
            o.checkReuse = true;
            o.inject = inj;
            o.injectEvery = 2;
            o.noise = {seed, 40, 40, 2};
            auto f = renderOnce(s, o);
            if (!f.ok()) {
                EXPECT_EQ(f.error().code, ExitCode::kCheckFailed) << f.error().message();
                EXPECT_NE(f.error().message().find("violation"), std::string::npos) << f.error().message();
                caught = true;
            }
        }
        EXPECT_TRUE(caught) << alloc::injectionName(inj) << " was not caught";
    }
}

// The old PPU window was a heuristic: when lists written ahead held every block, the list the
// RSX waited on could not get one. Streamed lists and the head's reserve guarantee progress.
TEST(DisplaySafety, NoDeadlockWithTwoBlocksOrListsLongerThanThePool) {
    const Scene s = gridScene(5000);
    auto ring = renderOnce(s, options(alloc::StrategyKind::kRing, 6, 4096, 184));
    ASSERT_TRUE(ring.ok()) << ring.error().message();
    for (uint32_t blocks : {184u, 3u, 2u}) {
        RenderOptions o = options(alloc::StrategyKind::kFencedBlocks, 6, 4096, blocks);
        o.watchdogMs = 60000;
        auto f = renderOnce(s, o);
        ASSERT_TRUE(f.ok()) << blocks << " blocks: " << f.error().message();
        EXPECT_EQ(f->stats.imageHash, ring->stats.imageHash) << blocks << " blocks";
        EXPECT_GT(f->stats.chunks, uint64_t{blocks} * 3) << "the lists were not longer than the pool";
    }
}

TEST(DisplaySafety, FrameStressComparesEveryFrameWithTheFirst) {
    const Scene s = gridScene(200);
    FrameStressOptions fo;
    fo.render = options(alloc::StrategyKind::kFencedBlocks, 6, 4096, 16);
    fo.maxFrames = 4;
    const FrameStressResult r = runFrameStress(s, s.cameras[0], fo);
    ASSERT_FALSE(r.failed) << r.error.message();
    EXPECT_EQ(r.frames, 4u);
    EXPECT_EQ(r.violations, 0u) << r.firstViolation;
    EXPECT_EQ(r.differingFrames, 0u) << r.firstDifference;
    EXPECT_GT(r.blocksReused, 0u);
    fo.render.inject = alloc::Injection::kReuseUnfenced;
    fo.render.injectEvery = 2;
    const FrameStressResult bad = runFrameStress(s, s.cameras[0], fo);
    EXPECT_TRUE(bad.failed || bad.violations > 0 || bad.differingFrames > 0);
    if (bad.failed) {
        EXPECT_EQ(bad.error.code, ExitCode::kCheckFailed) << bad.error.message();
    }
}

}  // namespace
