// The frame on the emulated RSX: what the G-buffer holds for a scene whose answer is known, and
// that the frame is bit-identical for any SPU count, job split, allocator and repeated runs.
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "renderer/frame.h"
#include "support/quad_mesh.h"

using namespace cf::render;

namespace {

using cf::render::testing::quad;

// A back wall (static, half in the sun's shadow by its baked light) and a small quad in front
// of it moving right (dynamic); a camera at +Z looking down −Z.
Scene testScene() {
    Scene s;
    s.source = "test";
    Material wall;
    wall.name = "wall";
    wall.albedo = glm::vec3(0.5f, 0.4f, 0.3f);
    wall.specPower = 64;
    wall.specIntensity = 0.25f;
    Material mover = wall;
    mover.name = "mover";
    mover.albedo = glm::vec3(0.2f, 0.6f, 0.2f);
    mover.emissive = glm::vec3(0.5f, 0.0f, 0.0f);
    s.materials = {wall, mover};
    s.meshes = {quad(4.0f, 0), quad(0.5f, 1)};
    Object w;
    w.name = "wall";
    w.mesh = 0;
    w.world = glm::translate(glm::mat4(1), glm::vec3(0, 0, -5));
    // Baked: the left half of the wall (x < 0) in the sun's shadow.
    for (const glm::vec3& p : s.meshes[0].positions) w.bakedVertexLight.push_back(glm::vec4(0.8f, 0.8f, 0.8f, p.x < 0 ? 0.0f : 1.0f));
    Object m;
    m.name = "mover";
    m.mesh = 1;
    m.dynamic = true;
    m.world = glm::translate(glm::mat4(1), glm::vec3(0, 0, -3));
    m.motion.amplitude = glm::vec3(1.0f, 0, 0);
    m.motion.frequency = 0.25f;  // x = sin(π t / 2): moving right at t = 0
    m.sh[0] = glm::vec3(0.3f);
    s.objects = {w, m};
    Camera c;
    c.name = "test";
    c.yfov = 1.0f;
    c.znear = 0.5f;
    c.zfar = 50.0f;
    s.cameras = {c};
    return s;
}

struct Rendered {
    FrameResult frame;
    const FrameImages::Channel& channel(const std::string& name) const {
        for (const auto& c : frame.images.gbuffer)
            if (c.name == name) return c;
        ADD_FAILURE() << "no channel " << name;
        return frame.images.gbuffer.front();
    }
    float at(const std::string& name, uint32_t x, uint32_t y) const { return channel(name).data[size_t{y} * frame.images.width + x]; }
};

Rendered render(const Scene& s, RenderOptions o, uint64_t frame = 0) {
    auto r = FrameRenderer::create(s, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
    auto f = (*r)->render(frame, s.cameras[0]);
    EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message());
    return {std::move(*f)};
}

RenderOptions small() {
    RenderOptions o;
    o.width = 96;
    o.height = 64;
    o.msaa = 2;
    o.spus = 2;
    o.rasterThreads = 2;
    o.sun = false;  // these tests read the G-buffer's and the lights' own terms (the sun: sun_test.cpp)
    return o;
}

}  // namespace

TEST(Frame, GBufferHoldsTheKillzoneTerms) {
    const Scene s = testScene();
    // The passes up to the tone map only (the exposure, grading and vignette passes after the
    // resolve: exposure_test.cpp; the HDR post chain: post_fx_test.cpp), so the count below is the
    // G-buffer frame's.
    RenderOptions o = small();
    o.autoExposure = false, o.grading = false, o.vignette = false;
    o.motionBlur = o.dof = o.bloom = false;
    o.grain = false;
    const Rendered r = render(s, o);
    const FrameStats& st = r.frame.stats;
    EXPECT_EQ(st.objectsVisible, 2u);
    ASSERT_EQ(st.passes.size(), 6u);
    EXPECT_EQ(st.passes[1].name, "geometry");
    EXPECT_EQ(st.passes[1].draws, 2u);
    EXPECT_GT(st.passes[1].fragmentsShaded, 0u);
    EXPECT_GT(st.commandBytes, 0u);
    EXPECT_GT(st.dataBytes, 0u);  // the program descriptors live in the blocks
    // Centre: the mover (in front); a point on the right of the wall; the top-left corner: the
    // wall covers the view (tan(0.5) · 5 ≈ 2.7 < 4), so every pixel is geometry.
    const uint32_t cx = 48, cy = 32, rx = 80, lx = 15;  // rx and lx mirror each other about the centre
    EXPECT_LT(r.at("depth", cx, cy), r.at("depth", rx, cy));  // the mover is nearer
    EXPECT_LT(r.at("depth", rx, cy), 1.0f);
    // Normals face the camera: view-space X, Y ≈ 0.
    EXPECT_NEAR(r.at("normal.X", rx, cy), 0.0f, 1e-3f);
    EXPECT_NEAR(r.at("normal.Y", rx, cy), 0.0f, 1e-3f);
    // Albedo (gamma-2 encoded, so within 8-bit steps), spec terms, baked sun occlusion.
    EXPECT_NEAR(r.at("albedo.R", rx, cy), 0.5f, 0.01f);
    EXPECT_NEAR(r.at("albedo.G", cx, cy), 0.6f, 0.01f);
    EXPECT_NEAR(r.at("spec.power", rx, cy), 64.0f, 64.0f * 0.05f);
    EXPECT_NEAR(r.at("spec.intensity", rx, cy), 0.25f, 0.01f);
    // The wall's sun visibility runs from 0 (x = −4) to 1 (x = +4), interpolated per vertex.
    EXPECT_GT(r.at("sun.occlusion", rx, cy), 0.6f);
    EXPECT_LT(r.at("sun.occlusion", lx, cy), 0.4f);
    EXPECT_NEAR(r.at("sun.occlusion", rx, cy) + r.at("sun.occlusion", lx, cy), 1.0f, 2.5f / 255.0f);
    // Light accumulation: wall = albedo · E / π (+ ambient · albedo).
    const float expected = 0.5f * (0.8f / 3.14159265f + s.ambient.x);
    EXPECT_NEAR(r.at("accum.R", rx, cy), expected, 4.0f / 255.0f);
    // The mover's emissive red adds to its accumulation.
    EXPECT_GT(r.at("accum.R", cx, cy), 0.5f);
    // Motion: the static wall has none, the mover moves right (+x pixels).
    EXPECT_EQ(r.at("motion.X", rx, cy), 0.0f);
    EXPECT_GT(r.at("motion.X", cx, cy), 0.5f);
    EXPECT_NEAR(r.at("motion.Y", cx, cy), 0.0f, 0.25f);
    // The final image is not black.
    uint64_t sum = 0;
    for (uint8_t v : r.frame.images.ldr) sum += v;
    EXPECT_GT(sum, r.frame.images.ldr.size() * 10);
}

TEST(Frame, SkyPixelsAreFarWithNoSunOcclusion) {
    Scene s = testScene();
    s.objects.pop_back();
    s.objects[0].world = glm::translate(glm::mat4(1), glm::vec3(3.5f, 0, -5));  // the wall on the right only
    const Rendered r = render(s, small());
    EXPECT_EQ(r.at("depth", 2, 32), 1.0f);
    EXPECT_EQ(r.at("sun.occlusion", 2, 32), 0.0f);
    EXPECT_NEAR(r.at("accum.B", 2, 32), s.skyColor.z, 4.0f / 255.0f);
    EXPECT_LT(r.at("depth", 94, 32), 1.0f);
}

TEST(Frame, BitIdenticalForAnySpuCountJobSplitAndAllocator) {
    const Scene s = testScene();
    RenderOptions o = small();
    o.spus = 1;
    o.geometryJobs = 1;
    const Rendered a = render(s, o, 3);
    o.spus = 6;
    o.geometryJobs = 2;
    const Rendered b = render(s, o, 3);
    EXPECT_EQ(a.frame.stats.imageHash, b.frame.stats.imageHash);
    EXPECT_EQ(a.frame.stats.gbufferHash, b.frame.stats.gbufferHash);
    for (auto kind : {cf::alloc::StrategyKind::kRing, cf::alloc::StrategyKind::kDoubleBuffer}) {
        o.allocator = kind;
        const Rendered c = render(s, o, 3);
        EXPECT_EQ(a.frame.stats.imageHash, c.frame.stats.imageHash) << cf::alloc::strategyName(kind);
        EXPECT_EQ(a.frame.stats.gbufferHash, c.frame.stats.gbufferHash) << cf::alloc::strategyName(kind);
    }
    // A different frame moves the mover: a different image (the hash can fail).
    const Rendered d = render(s, o, 4);
    EXPECT_NE(a.frame.stats.gbufferHash, d.frame.stats.gbufferHash);
}

// The tone map resolves 2× MSAA through the texture unit's quincunx filter: the same as the box
// resolve inside flat regions, different along edges.
TEST(Frame, QuincunxResolveDiffersFromTheBoxOnlyAtEdges) {
    const Scene s = testScene();
    RenderOptions o = small();
    // A fixed exposure: the automatic one follows the image's log-average, which the filter moves
    // a little, and would change every pixel of the LDR image, not the edges only.
    o.autoExposure = false;
    const Rendered q = render(s, o);
    o.quincunx = false;
    const Rendered b = render(s, o);
    const auto& lq = q.frame.images.ldr;
    const auto& lb = b.frame.images.ldr;
    size_t differing = 0;
    for (size_t i = 0; i < lq.size(); i += 4) differing += lq[i] != lb[i] || lq[i + 1] != lb[i + 1] || lq[i + 2] != lb[i + 2];
    EXPECT_GT(differing, 0u);               // the mover's edges
    EXPECT_LT(differing, lq.size() / 4 / 10);  // not the flat wall
    // A pixel well inside the wall: identical.
    const size_t p = (size_t{20} * 96 + 80) * 4;
    EXPECT_EQ(lq[p], lb[p]);
    EXPECT_EQ(lq[p + 1], lb[p + 1]);
    // The HDR image (frame.exr) is the resolve's output: the same filter, so the same edges.
    const auto& hq = q.frame.images.hdr;
    const auto& hb = b.frame.images.hdr;
    size_t hdrDiffering = 0;
    for (size_t i = 0; i < hq.size(); i += 4) hdrDiffering += hq[i] != hb[i] || hq[i + 1] != hb[i + 1] || hq[i + 2] != hb[i + 2];
    EXPECT_GT(hdrDiffering, 0u);
    EXPECT_LT(hdrDiffering, hq.size() / 4 / 10);
    EXPECT_EQ(hq[p], hb[p]);
}

TEST(Frame, BadOptionsAreErrorsNotCrashes) {
    const Scene s = testScene();
    RenderOptions o = small();
    o.msaa = 3;
    auto r = FrameRenderer::create(s, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message().find("MSAA"), std::string::npos);
    o = small();
    o.width = 5;
    EXPECT_FALSE(FrameRenderer::create(s, o).ok());
}
