// The frame's state across frames (docs/RENDERER.md "Across frames"): RT2's motion
// vectors carry the camera's motion from the previous frame, and a moving dynamic object takes
// its SH and sun visibility from the probe grid where it is in each frame. The expected values are
// computed here from the cameras, the scene's known geometry and the hand-built probe grid.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "renderer/frame.h"
#include "support/quad_mesh.h"

using namespace cf::render;

namespace {

using cf::render::testing::quad;

constexpr uint32_t kWidth = 96, kHeight = 64;
constexpr float kWallZ = -6.0f;
constexpr float kMotionStep = 0.25f;  // RT2 stores motion in ¼-pixel steps

RenderOptions small() {
    RenderOptions o;
    o.width = kWidth;
    o.height = kHeight;
    o.msaa = 2;
    o.spus = 2;
    o.rasterThreads = 2;
    o.sun = false;  // these tests read the G-buffer's and the lights' own terms (the sun: sun_test.cpp)
    return o;
}

Camera testCamera() {
    Camera c;
    c.name = "test";
    c.yfov = 1.0f;
    c.znear = 0.5f;
    c.zfar = 50.0f;
    return c;
}

// A static wall filling the view (16 m × 16 m at 6 m; the view is 9.8 m × 6.6 m there), baked light.
Object wallObject(const Scene& s) {
    Object w;
    w.name = "wall";
    w.mesh = 0;
    w.world = glm::translate(glm::mat4(1), glm::vec3(0, 0, kWallZ));
    for (size_t i = 0; i < s.meshes[0].positions.size(); ++i) w.bakedVertexLight.push_back(glm::vec4(0.8f, 0.8f, 0.8f, 1.0f));
    return w;
}

Scene wallScene() {
    Scene s;
    s.source = "test";
    Material wall;
    wall.name = "wall";
    wall.albedo = glm::vec3(0.5f, 0.4f, 0.3f);
    s.materials = {wall};
    s.meshes = {quad(8.0f, 0)};
    s.objects = {wallObject(s)};
    s.cameras = {testCamera()};
    return s;
}

const std::vector<float>& channel(const FrameResult& f, const std::string& name) {
    for (const auto& c : f.images.gbuffer)
        if (c.name == name) return c.data;
    ADD_FAILURE() << "no channel " << name;
    return f.images.gbuffer.front().data;
}
float at(const FrameResult& f, const std::string& name, uint32_t x, uint32_t y) { return channel(f, name)[size_t{y} * kWidth + x]; }

FrameResult renderWith(FrameRenderer& r, uint64_t frame, const Camera& c) {
    auto f = r.render(frame, c);
    EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message());
    return f.ok() ? std::move(*f) : FrameResult{};
}

std::unique_ptr<FrameRenderer> renderer(const Scene& s, const RenderOptions& o = small()) {
    auto r = FrameRenderer::create(s, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
    return r.ok() ? std::move(*r) : nullptr;
}

// This test's own projection of a camera (the glTF conventions: looks down −Z, +Y up).
glm::mat4 viewProj(const Camera& c) {
    return glm::perspective(c.yfov, static_cast<float>(kWidth) / static_cast<float>(kHeight), c.znear, c.zfar) *
           glm::inverse(c.world);
}

// Window position in pixels (x right, y down) of world point p.
glm::vec2 window(const glm::mat4& vp, const glm::vec3& p) {
    const glm::vec4 c = vp * glm::vec4(p, 1.0f);
    return {(c.x / c.w * 0.5f + 0.5f) * static_cast<float>(kWidth), (0.5f - c.y / c.w * 0.5f) * static_cast<float>(kHeight)};
}

// The wall point camera `c` sees through the centre of pixel (x, y).
glm::vec3 wallPointAt(const Camera& c, uint32_t x, uint32_t y) {
    const glm::vec2 ndc((static_cast<float>(x) + 0.5f) / kWidth * 2.0f - 1.0f, 1.0f - (static_cast<float>(y) + 0.5f) / kHeight * 2.0f);
    const glm::vec4 far = glm::inverse(viewProj(c)) * glm::vec4(ndc, 0.5f, 1.0f);
    const glm::vec3 eye(c.world[3]), dir = glm::vec3(far) / far.w - eye;
    return eye + dir * ((kWallZ - eye.z) / dir.z);
}

}  // namespace

// The camera moves right and up between two frames: the static wall moves left and down on the
// screen by the amount the two cameras' projections of it give, at every pixel.
TEST(FrameHistory, MovingCameraGivesTheWallsScreenMotion) {
    const Scene s = wallScene();
    const Camera c0 = s.cameras[0];
    Camera c1 = c0;
    c1.world = glm::translate(c0.world, glm::vec3(0.3f, 0.2f, 0.0f));
    auto r = renderer(s);
    ASSERT_TRUE(r);
    renderWith(*r, 0, c0);
    const FrameResult f1 = renderWith(*r, 1, c1);
    ASSERT_EQ(f1.images.width, kWidth);
    const glm::mat4 vp0 = viewProj(c0), vp1 = viewProj(c1);
    size_t checked = 0;
    for (uint32_t y = 0; y < kHeight; ++y)
        for (uint32_t x = 0; x < kWidth; ++x) {
            ASSERT_LT(at(f1, "depth", x, y), 1.0f) << "the wall covers the view";
            const glm::vec3 p = wallPointAt(c1, x, y);
            const glm::vec2 expected = window(vp1, p) - window(vp0, p);  // this frame's minus the previous frame's
            ASSERT_NEAR(at(f1, "motion.X", x, y), expected.x, kMotionStep) << x << "," << y;
            ASSERT_NEAR(at(f1, "motion.Y", x, y), expected.y, kMotionStep) << x << "," << y;
            ++checked;
        }
    EXPECT_EQ(checked, size_t{kWidth} * kHeight);
    // The sign and size: moving right and up, the wall slides left (−x) and down (+y) by a few
    // pixels (0.3 m and 0.2 m at 6 m: Δndc = 0.3 / (6 · tan 0.5 · 1.5), 0.2 / (6 · tan 0.5)).
    const float mx = at(f1, "motion.X", 20, 20), my = at(f1, "motion.Y", 20, 20);
    EXPECT_NEAR(mx, -0.3f / (6.0f * std::tan(0.5f) * 1.5f) * kWidth * 0.5f, kMotionStep);
    EXPECT_NEAR(my, 0.2f / (6.0f * std::tan(0.5f)) * kHeight * 0.5f, kMotionStep);
    EXPECT_LT(mx, -2.0f);
    EXPECT_GT(my, 1.5f);
}

// A still camera: no motion on static geometry in any frame. Without history — the first frame
// a renderer draws, or a frame that does not follow the previous one — there is no camera motion
// either.
TEST(FrameHistory, StillCameraAndNoHistoryGiveNoMotion) {
    const Scene s = wallScene();
    const Camera c0 = s.cameras[0];
    Camera c1 = c0;
    c1.world = glm::translate(c0.world, glm::vec3(0.3f, 0.2f, 0.0f));
    auto zeroMotion = [](const FrameResult& f) {
        const auto &mx = channel(f, "motion.X"), &my = channel(f, "motion.Y");
        for (size_t i = 0; i < mx.size(); ++i)
            if (mx[i] != 0.0f || my[i] != 0.0f) return false;
        return !mx.empty();
    };
    {
        auto r = renderer(s);
        ASSERT_TRUE(r);
        EXPECT_TRUE(zeroMotion(renderWith(*r, 0, c0)));
        EXPECT_TRUE(zeroMotion(renderWith(*r, 1, c0)));
        EXPECT_TRUE(zeroMotion(renderWith(*r, 2, c0)));
        EXPECT_FALSE(zeroMotion(renderWith(*r, 3, c1)));  // the control: the camera moved
        // A cut to another camera (another name) has no camera history, however far it is.
        Camera other = c0;
        other.name = c0.name + " (the other camera)";
        other.world = glm::translate(c0.world, glm::vec3(-2.0f, 0.5f, 1.0f));
        EXPECT_TRUE(zeroMotion(renderWith(*r, 4, other)));
    }
    {
        auto r = renderer(s);
        ASSERT_TRUE(r);
        EXPECT_TRUE(zeroMotion(renderWith(*r, 1, c1)));  // the first frame this renderer draws
        EXPECT_TRUE(zeroMotion(renderWith(*r, 5, c0)));  // not frame 2: no history
    }
}

namespace {

// A 2×2×2 probe grid over x, y ∈ [−4, 4], z ∈ [−10, 0] whose light depends on x only: SH band 0
// (grey) 0.5 and sun visibility 0 at x = −4, 2.5 and 1 at x = +4. The trilinear blend at x is
// then f = (x + 4) / 8 of the way.
ProbeGrid xRampGrid() {
    ProbeGrid g;
    g.bounds.min = {-4, -4, -10};
    g.bounds.max = {4, 4, 0};
    g.dims = {2, 2, 2};
    g.sh.assign(8, SH9{});
    g.sunVisibility.assign(8, 0.0f);
    for (size_t i = 0; i < 8; ++i) {
        const bool right = (i % 2) == 1;  // x fastest
        g.sh[i][0] = glm::vec3(right ? 2.5f : 0.5f);
        g.sunVisibility[i] = right ? 1.0f : 0.0f;
    }
    return g;
}

// The grid's prediction at x: SH with band 0 only, and the sun visibility.
SH9 predictedSh(float x) {
    const float f = (x + 4.0f) / 8.0f;
    SH9 sh{};
    sh[0] = glm::vec3(0.5f + 2.0f * f);
    return sh;
}

constexpr float kMoverZ = -5.0f;

// The wall, a mover (dynamic, x = 3 · sin(2π · 0.25 · t)) and a still dynamic object at x = −2,
// both facing the camera; neither carries baked SH of its own (as if never baked): what they show
// comes from the grid in the frame.
Scene probeScene() {
    Scene s = wallScene();
    Material white;
    white.name = "white";
    white.albedo = glm::vec3(1.0f);
    s.materials.push_back(white);
    s.meshes.push_back(quad(0.5f, 1));
    Object mover;
    mover.name = "mover";
    mover.mesh = 1;
    mover.dynamic = true;
    mover.world = glm::translate(glm::mat4(1), glm::vec3(0, 0, kMoverZ));
    mover.motion.amplitude = glm::vec3(3.0f, 0, 0);
    mover.motion.frequency = 0.25f;
    Object still = mover;
    still.name = "still";
    still.world = glm::translate(glm::mat4(1), glm::vec3(-2.0f, 1.5f, kMoverZ));
    still.motion = {};
    s.objects.push_back(mover);
    s.objects.push_back(still);
    s.probes = xRampGrid();
    return s;
}

// RT0 of a white, unlit, non-emissive surface facing +Z lit by `sh`: E / π + ambient.
float expectedAccum(const Scene& s, const SH9& sh) { return shIrradiance(sh, {0, 0, 1}).r / 3.14159265f + s.ambient.r; }

glm::ivec2 pixelOf(const Camera& c, const glm::vec3& p) { return glm::ivec2(glm::floor(window(viewProj(c), p))); }

}  // namespace

// The mover's SH and sun visibility follow it through the grid: at t = 0 it is at x = 0
// (halfway), at t = 1 s at x = 3 (7/8 of the way to the bright, sunlit side). The still object
// and the static wall keep theirs.
TEST(FrameHistory, MovingObjectResamplesTheProbesEveryFrame) {
    const Scene s = probeScene();
    const Camera c = s.cameras[0];
    auto r = renderer(s);
    ASSERT_TRUE(r);
    const FrameResult f0 = renderWith(*r, 0, c);
    const FrameResult f30 = renderWith(*r, 30, c);  // t = 30 / 30 s = 1 s
    const float x0 = 0.0f, x30 = 3.0f * static_cast<float>(std::sin(2.0 * M_PI * 0.25 * 1.0));
    ASSERT_NEAR(x30, 3.0f, 1e-5f);
    const glm::ivec2 p0 = pixelOf(c, {x0, 0, kMoverZ}), p30 = pixelOf(c, {x30, 0, kMoverZ});
    ASSERT_GT(p30.x, p0.x + 20);  // it moved across the screen
    ASSERT_LT(p30.x, static_cast<int>(kWidth));
    const auto pick = [](const FrameResult& f, const std::string& name, glm::ivec2 p) {
        return at(f, name, static_cast<uint32_t>(p.x), static_cast<uint32_t>(p.y));
    };
    constexpr float kByte = 1.0f / 255.0f, kAccumStep = 4.0f / 255.0f;
    // Sun visibility (RT3.a, 8 bits): f = (x + 4) / 8.
    EXPECT_NEAR(pick(f0, "sun.occlusion", p0), 0.5f, kByte);
    EXPECT_NEAR(pick(f30, "sun.occlusion", p30), 0.875f, kByte);
    // The SH's irradiance in RT0 (8 bits over [0, 4]).
    EXPECT_NEAR(pick(f0, "accum.R", p0), expectedAccum(s, predictedSh(x0)), kAccumStep);
    EXPECT_NEAR(pick(f30, "accum.R", p30), expectedAccum(s, predictedSh(x30)), kAccumStep);
    EXPECT_GT(pick(f30, "accum.R", p30), pick(f0, "accum.R", p0) + 3 * kAccumStep);

    // The still dynamic object: the grid's light at x = −2 in both frames, the same bits.
    const glm::ivec2 ps = pixelOf(c, {-2.0f, 1.5f, kMoverZ});
    EXPECT_NEAR(pick(f0, "sun.occlusion", ps), 0.25f, kByte);
    EXPECT_NEAR(pick(f0, "accum.R", ps), expectedAccum(s, predictedSh(-2.0f)), kAccumStep);
    EXPECT_EQ(pick(f0, "sun.occlusion", ps), pick(f30, "sun.occlusion", ps));
    EXPECT_EQ(pick(f0, "accum.R", ps), pick(f30, "accum.R", ps));
    // The static wall (its baked vertex light), away from both objects: unchanged.
    for (const glm::ivec2 pw : {glm::ivec2(4, 60), glm::ivec2(90, 4)}) {
        EXPECT_EQ(pick(f0, "sun.occlusion", pw), pick(f30, "sun.occlusion", pw));
        EXPECT_EQ(pick(f0, "accum.R", pw), pick(f30, "accum.R", pw));
        EXPECT_NEAR(pick(f0, "sun.occlusion", pw), 1.0f, kByte);
    }

    // Deterministic on the SPUs: the same frame with one SPU and one geometry job.
    RenderOptions one = small();
    one.spus = 1;
    one.geometryJobs = 1;
    auto r1 = renderer(s, one);
    ASSERT_TRUE(r1);
    EXPECT_EQ(renderWith(*r1, 30, c).stats.gbufferHash, f30.stats.gbufferHash);
}
