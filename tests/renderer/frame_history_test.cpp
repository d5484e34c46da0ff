// The frame's state across frames (docs/RENDERER.md "Across frames"): RT2's motion vectors
// carry the camera's motion from the previous frame. The expected values are computed here from
// the cameras and the scene's known geometry.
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
    }
    {
        auto r = renderer(s);
        ASSERT_TRUE(r);
        EXPECT_TRUE(zeroMotion(renderWith(*r, 1, c1)));  // the first frame this renderer draws
        EXPECT_TRUE(zeroMotion(renderWith(*r, 5, c0)));  // not frame 2: no history
    }
}
