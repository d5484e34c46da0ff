// The forward pass's particles and coronas (docs/RENDERER.md "Forward pass: particles and
// coronas"): the simulation is a function of (seed, time) only and the frame is bit-identical for
// any SPU count and allocator; switching particles off changes only the pixels their emitters can
// reach; a corona hidden behind a wall draws nothing (its query's conditional rendering) and its
// fade reaches what its query measures in the documented number of frames; golden images of both.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include <glm/gtc/matrix_transform.hpp>

#include "frame_view.h"
#include "particles.h"
#include "passes/passes.h"
#include "programs.h"
#include "renderer/frame.h"
#include "support/effects.h"
#include "support/png.h"
#include "support/reduced_street.h"

namespace cf::render {
namespace {

const Scene& street() { return cf::render::testing::reducedStreet(); }

// The small frame with the particles and the coronas each on or off.
// The small frame with the other effects off (tests/support/effects.h): the post chain would
// spread the particles' and coronas' light (bloom, blur) and carry it over frames (adaptation).
RenderOptions small(bool particles, bool coronas) {
    RenderOptions o = cf::render::testing::withoutEffects(cf::render::testing::smallFrame());
    o.particles = particles;
    o.coronas = coronas;
    return o;
}

std::vector<FrameResult> renderFrames(const Scene& scene, const RenderOptions& o, const std::vector<const Camera*>& cameras,
                                      uint64_t firstFrame = 0) {
    std::vector<FrameResult> out;
    auto r = FrameRenderer::create(scene, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
    if (!r.ok()) return out;
    for (size_t i = 0; i < cameras.size(); ++i) {
        auto f = (*r)->render(firstFrame + i, *cameras[i]);
        EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message());
        if (!f.ok()) return out;
        out.push_back(std::move(*f));
    }
    return out;
}
FrameResult renderOne(const Scene& scene, const RenderOptions& o, const Camera& camera, uint64_t frame = 0) {
    auto v = renderFrames(scene, o, {&camera}, frame);
    return v.empty() ? FrameResult{} : std::move(v.front());
}

bool sameParticles(const std::vector<Particle>& a, const std::vector<Particle>& b) {
    if (a.size() != b.size()) return false;
    for (size_t i = 0; i < a.size(); ++i)
        if (a[i].id != b[i].id || a[i].position != b[i].position || a[i].radius != b[i].radius || a[i].alpha != b[i].alpha)
            return false;
    return true;
}

// The same (seed, t) gives the same particles on any thread and in any order of evaluation; a
// different seed or time gives others; the live count is what the rate and lifetime allow.
TEST(Particles, SimulationDependsOnlyOnSeedAndTime) {
    ASSERT_FALSE(street().emitters.empty());
    for (const Emitter& e : street().emitters) {
        const double t = 7.25;
        const std::vector<Particle> a = simulateEmitter(e, t);
        ASSERT_FALSE(a.empty()) << e.name;
        EXPECT_LE(a.size(), maxLiveParticles(e)) << e.name;
        // Another thread, after evaluating other times first.
        std::vector<Particle> b;
        std::thread th([&] {
            for (double u : {0.0, 100.0, 3.5}) (void)simulateEmitter(e, u);
            b = simulateEmitter(e, t);
        });
        th.join();
        EXPECT_TRUE(sameParticles(a, b)) << e.name;
        Emitter other = e;
        other.seed ^= 0x5555;
        EXPECT_FALSE(sameParticles(a, simulateEmitter(other, t))) << e.name;
        EXPECT_FALSE(sameParticles(a, simulateEmitter(e, t + 1.0 / 30.0))) << e.name;
        const Bounds bounds = emitterBounds(e);
        for (const Particle& p : a) {
            EXPECT_TRUE(glm::all(glm::greaterThanEqual(p.position - glm::vec3(p.radius), bounds.min))) << e.name;
            EXPECT_TRUE(glm::all(glm::lessThanEqual(p.position + glm::vec3(p.radius), bounds.max))) << e.name;
        }
    }
}

// The street's frame with its particles and coronas is bit-identical for 1 and 6 SPUs and for
// every allocator, and draws particles.
TEST(Particles, FrameBitIdenticalForAnySpuCountAndAllocator) {
    const Camera& cam = street().cameras.front();
    RenderOptions o = small(true, true);
    o.spus = 1;
    const FrameResult ref = renderOne(street(), o, cam, 30);
    EXPECT_GT(ref.stats.particles.drawn, 0u);
    EXPECT_GT(ref.stats.particles.vertexBytes, 0u);
    EXPECT_EQ(ref.stats.particles.vertexBytes, ref.stats.particles.drawn * 4 * kParticleVertexStride);
    for (auto [spus, kind] : {std::pair{6, alloc::StrategyKind::kFencedBlocks}, std::pair{6, alloc::StrategyKind::kRing},
                              std::pair{3, alloc::StrategyKind::kDoubleBuffer}}) {
        o.spus = spus;
        o.allocator = kind;
        const FrameResult f = renderOne(street(), o, cam, 30);
        EXPECT_EQ(f.stats.imageHash, ref.stats.imageHash) << spus << " SPUs, " << alloc::strategyName(kind);
        EXPECT_EQ(f.stats.particles.simulated, ref.stats.particles.simulated);
        EXPECT_EQ(f.stats.particles.drawn, ref.stats.particles.drawn);
    }
    // At half resolution too.
    o.particlesHalfRes = true;
    o.spus = 1;
    o.allocator = alloc::StrategyKind::kFencedBlocks;
    const FrameResult half1 = renderOne(street(), o, cam, 30);
    o.spus = 6;
    o.allocator = alloc::StrategyKind::kRing;
    EXPECT_EQ(renderOne(street(), o, cam, 30).stats.imageHash, half1.stats.imageHash);
    EXPECT_NE(half1.stats.imageHash, ref.stats.imageHash);
    // Over frames: the coronas' fades (carried from frame to frame) agree too.
    o.particlesHalfRes = false;
    const std::vector<const Camera*> cams(4, &cam);
    o.spus = 1;
    o.allocator = alloc::StrategyKind::kFencedBlocks;
    const std::vector<FrameResult> seq1 = renderFrames(street(), o, cams);
    o.spus = 6;
    o.allocator = alloc::StrategyKind::kDoubleBuffer;
    const std::vector<FrameResult> seq6 = renderFrames(street(), o, cams);
    ASSERT_EQ(seq1.size(), cams.size());
    ASSERT_EQ(seq6.size(), cams.size());
    for (size_t i = 0; i < cams.size(); ++i) {
        EXPECT_EQ(seq1[i].stats.imageHash, seq6[i].stats.imageHash) << "frame " << i;
        ASSERT_EQ(seq1[i].stats.coronas.size(), seq6[i].stats.coronas.size());
        for (size_t j = 0; j < seq1[i].stats.coronas.size(); ++j) EXPECT_EQ(seq1[i].stats.coronas[j].fade, seq6[i].stats.coronas[j].fade);
    }
    float fade = 0;
    for (const FrameStats::Corona& c : seq1.back().stats.coronas) fade = std::max(fade, c.fade);
    EXPECT_GT(fade, 0.5f) << "no corona faded in";
}

// Where an emitter can draw on screen: the window rectangle of its bounds' corners, grown by 2
// pixels; the whole screen when a corner is behind the camera.
struct Rect {
    float x0, y0, x1, y1;
};
Rect screenBounds(const Bounds& b, const FrameView& fv, float W, float H) {
    Rect r{1e30f, 1e30f, -1e30f, -1e30f};
    for (int i = 0; i < 8; ++i) {
        const glm::vec3 p((i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y, (i & 4) ? b.max.z : b.min.z);
        const glm::vec4 c = fv.viewProj * glm::vec4(p, 1.0f);
        if (c.w <= 0.01f) return {-1e30f, -1e30f, 1e30f, 1e30f};
        const float x = (c.x / c.w * 0.5f + 0.5f) * W, y = (0.5f - c.y / c.w * 0.5f) * H;
        r.x0 = std::min(r.x0, x), r.x1 = std::max(r.x1, x), r.y0 = std::min(r.y0, y), r.y1 = std::max(r.y1, y);
    }
    r.x0 -= 2, r.y0 -= 2, r.x1 += 2, r.y1 += 2;
    return r;
}

// Particles off: the image differs only inside the emitters' screen bounds (the dust, which
// fills the view, is left out so the rest of the frame is checked), and it does differ there.
TEST(Particles, OffChangesOnlyThePixelsTheEmittersReach) {
    Scene s = street();
    std::erase_if(s.emitters, [](const Emitter& e) { return e.kind == EmitterKind::kDust; });
    ASSERT_FALSE(s.emitters.empty());
    const Camera& cam = s.cameras.front();
    const RenderOptions on = small(true, false), off = small(false, false);
    const FrameResult a = renderOne(s, on, cam, 30), b = renderOne(s, off, cam, 30);
    ASSERT_EQ(a.images.hdr.size(), b.images.hdr.size());
    ASSERT_GT(a.stats.particles.drawn, 0u);
    EXPECT_EQ(b.stats.particles.drawn, 0u);
    const FrameView fv = FrameView::from(cam, on.width, on.height);
    std::vector<Rect> rects;
    for (const Emitter& e : s.emitters) rects.push_back(screenBounds(emitterBounds(e), fv, static_cast<float>(on.width), static_cast<float>(on.height)));
    uint32_t inside = 0, outside = 0;
    for (uint32_t y = 0; y < on.height; ++y)
        for (uint32_t x = 0; x < on.width; ++x) {
            const size_t i = (size_t{y} * on.width + x) * 4;
            bool differs = false;
            for (int c = 0; c < 3; ++c) differs |= a.images.hdr[i + c] != b.images.hdr[i + c];
            if (!differs) continue;
            const float px = static_cast<float>(x) + 0.5f, py = static_cast<float>(y) + 0.5f;
            const bool near = std::any_of(rects.begin(), rects.end(), [&](const Rect& r) { return px >= r.x0 && px <= r.x1 && py >= r.y0 && py <= r.y1; });
            (near ? inside : outside) += 1;
        }
    EXPECT_GT(inside, 0u) << "the particles changed nothing";
    EXPECT_EQ(outside, 0u) << "pixels changed away from every emitter";
}

// Half resolution against full: the difference lies only where the emitters reach, and it is
// bounded by the particles' own effect — in sum at most half of what the particles change, per
// pixel at most the largest change they make.
TEST(Particles, HalfResolutionDiffersOnlyNearParticlesAndBoundedly) {
    Scene s = street();
    std::erase_if(s.emitters, [](const Emitter& e) { return e.kind == EmitterKind::kDust; });
    const Camera& cam = s.cameras.front();
    RenderOptions half = small(true, false);
    half.particlesHalfRes = true;
    const FrameResult h = renderOne(s, half, cam, 30), f = renderOne(s, small(true, false), cam, 30),
                      off = renderOne(s, small(false, false), cam, 30);
    ASSERT_EQ(h.images.hdr.size(), f.images.hdr.size());
    ASSERT_EQ(off.images.hdr.size(), f.images.hdr.size());
    EXPECT_EQ(h.stats.particles.drawn, f.stats.particles.drawn);
    const FrameView fv = FrameView::from(cam, half.width, half.height);
    std::vector<Rect> rects;
    for (const Emitter& e : s.emitters)
        rects.push_back(screenBounds(emitterBounds(e), fv, static_cast<float>(half.width), static_cast<float>(half.height)));
    double halfErr = 0, effect = 0;
    float maxHalfErr = 0, maxEffect = 0;
    uint32_t outside = 0, differing = 0;
    for (uint32_t y = 0; y < half.height; ++y)
        for (uint32_t x = 0; x < half.width; ++x) {
            const size_t i = (size_t{y} * half.width + x) * 4;
            float e = 0, p = 0;
            for (int c = 0; c < 3; ++c) e += std::abs(h.images.hdr[i + c] - f.images.hdr[i + c]), p += std::abs(f.images.hdr[i + c] - off.images.hdr[i + c]);
            halfErr += e, effect += p;
            maxHalfErr = std::max(maxHalfErr, e), maxEffect = std::max(maxEffect, p);
            if (e == 0) continue;
            ++differing;
            const float px = static_cast<float>(x) + 0.5f, py = static_cast<float>(y) + 0.5f;
            outside += std::none_of(rects.begin(), rects.end(), [&](const Rect& r) { return px >= r.x0 && px <= r.x1 && py >= r.y0 && py <= r.y1; });
        }
    EXPECT_GT(differing, 0u) << "half resolution changed nothing";
    EXPECT_EQ(outside, 0u);
    EXPECT_GT(effect, 0.0);
    EXPECT_LE(halfErr, 0.5 * effect);
    EXPECT_LE(maxHalfErr, maxEffect);
}

// A corona test scene: a grey ground, a wall, a street lamp with a corona; camera A sees the lamp
// past the wall's end, camera B has the wall between it and the lamp.
struct CoronaScene {
    Scene scene;
    Camera seen, hidden;
};
CoronaScene coronaScene() {
    CoronaScene cs;
    Scene& s = cs.scene;
    s.source = "test";
    Material m;
    m.albedo = glm::vec3(0.5f);
    s.materials = {m};
    auto quad = [](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d, glm::vec3 n) {
        Mesh q;
        q.positions = {a, b, c, d};
        q.normals.assign(4, n);
        q.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
        q.tangents.assign(4, glm::vec4(1, 0, 0, 1));
        q.indices = {0, 1, 2, 0, 2, 3};
        q.computeBounds();
        return q;
    };
    s.meshes = {quad({-20, 0, 20}, {20, 0, 20}, {20, 0, -20}, {-20, 0, -20}, {0, 1, 0}),
                quad({0.5f, 0, -2}, {6, 0, -2}, {6, 5, -2}, {0.5f, 5, -2}, {0, 0, 1})};
    for (int i = 0; i < 2; ++i) {
        Object o;
        o.mesh = i;
        o.bakedVertexLight.assign(4, glm::vec4(0.2f, 0.2f, 0.2f, 1.0f));
        s.objects.push_back(o);
    }
    Light l;
    l.name = "lamp";
    l.position = glm::vec3(0, 2, -5);
    l.color = glm::vec3(1.0f, 0.62f, 0.28f);
    l.intensity = 4.0f;
    l.range = 8.0f;
    l.corona = true;
    s.lights = {l};
    s.sun.intensity = 0.0f;
    auto camera = [](glm::vec3 eye) {
        Camera c;
        c.world = glm::inverse(glm::lookAt(eye, glm::vec3(0, 2, -5), glm::vec3(0, 1, 0)));
        c.yfov = 0.9f;
        c.znear = 0.1f;
        c.zfar = 100.0f;
        return c;
    };
    cs.seen = camera({-3, 2, 5});
    cs.hidden = camera({3, 2, 5});
    s.cameras = {cs.seen, cs.hidden};
    return cs;
}

// The first frame has no history: the fade is 1, and in view and unhidden the query passes all
// its samples, so it stays 1. Then hidden behind the wall: the flare, still at its full
// intensity in the first hidden frame, is not drawn — the image is the one without coronas —
// and the fade falls as documented: (1 − kCoronaFade)^k after k hidden frames, within 5 % of 0
// after kCoronaFadeFrames and not before.
TEST(Coronas, HiddenLightDrawsNothingAndTheFadeFollowsTheQuery) {
    const CoronaScene cs = coronaScene();
    const RenderOptions on = small(false, true), off = small(false, false);
    const uint32_t n = kCoronaFadeFrames;
    std::vector<const Camera*> cams(n + 1, &cs.seen);
    for (uint32_t i = 0; i <= n; ++i) cams.push_back(&cs.hidden);
    const std::vector<FrameResult> f = renderFrames(cs.scene, on, cams);
    ASSERT_EQ(f.size(), cams.size());
    const std::vector<FrameResult> ref = renderFrames(cs.scene, off, cams);
    ASSERT_EQ(ref.size(), cams.size());
    for (uint32_t i = 0; i <= n; ++i) {
        ASSERT_EQ(f[i].stats.coronas.size(), 1u);
        const FrameStats::Corona& c = f[i].stats.coronas[0];
        EXPECT_GT(c.querySamples, 0u) << "frame " << i;
        EXPECT_FLOAT_EQ(c.visible, 1.0f) << "frame " << i;
        EXPECT_FLOAT_EQ(c.fade, 1.0f) << "frame " << i;
        EXPECT_NE(f[i].stats.imageHash, ref[i].stats.imageHash) << "frame " << i << ": the corona drew nothing";
    }
    for (uint32_t i = n + 1; i < f.size(); ++i) {
        const FrameStats::Corona& c = f[i].stats.coronas[0];
        EXPECT_GT(c.querySamples, 0u) << "frame " << i << ": in view, queried";
        EXPECT_EQ(c.visible, 0.0f) << "frame " << i;
        EXPECT_NEAR(c.fade, std::pow(1.0f - kCoronaFade, static_cast<float>(i - n - 1)), 1e-5f) << "frame " << i;
        // Hidden: nothing drawn even while the fade is still high.
        EXPECT_EQ(f[i].stats.imageHash, ref[i].stats.imageHash) << "frame " << i;
        EXPECT_EQ(f[i].images.hdr, ref[i].images.hdr) << "frame " << i;
    }
    EXPECT_FLOAT_EQ(f[n + 1].stats.coronas[0].fade, 1.0f) << "the first hidden frame has the fade of the frames before";
    EXPECT_GT(f[f.size() - 2].stats.coronas[0].fade, 0.05f) << "within 5 % before kCoronaFadeFrames";
    EXPECT_LT(f.back().stats.coronas[0].fade, 0.05f) << "not within 5 % after kCoronaFadeFrames";
}

cf::test::Rgba8Image ldrImage(const FrameResult& f) { return {f.images.width, f.images.height, f.images.ldr}; }

// Golden images at 160 × 96: the street with particles only, looking at the first smoke from the
// middle of the street, and with coronas only (faded in).
TEST(Particles, GoldenImage) {
    const Emitter& smoke = street().emitters.front();
    ASSERT_EQ(smoke.kind, EmitterKind::kSmoke);
    Camera cam = street().cameras.front();
    const glm::vec3 target = smoke.position + glm::vec3(0.0f, 1.2f, 0.0f);
    const glm::vec3 eye(0.0f, 1.7f, smoke.position.z + 7.0f);
    cam.world = glm::inverse(glm::lookAt(eye, target, glm::vec3(0, 1, 0)));
    const FrameResult f = renderOne(street(), small(true, false), cam, 30);
    EXPECT_GT(f.stats.particles.drawn, 0u);
    ASSERT_FALSE(f.images.ldr.empty());
    EXPECT_EQ(cf::test::checkGolden("particles", ldrImage(f), 2), "");
}

TEST(Coronas, GoldenImage) {
    const Camera& cam = street().cameras.front();
    std::vector<const Camera*> cams(kCoronaFadeFrames + 3, &cam);
    const std::vector<FrameResult> f = renderFrames(street(), small(false, true), cams);
    ASSERT_EQ(f.size(), cams.size());
    uint64_t queried = 0;
    for (const FrameStats::Corona& c : f.back().stats.coronas) queried += c.querySamples > 0;
    EXPECT_GT(queried, 0u);
    EXPECT_EQ(cf::test::checkGolden("coronas", ldrImage(f.back()), 2), "");
}

}  // namespace
}  // namespace cf::render
