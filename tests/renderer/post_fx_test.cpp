// The HDR post chain (docs/RENDERER.md "Post chain"): motion blur, depth of field and bloom. Per
// effect a golden image with only that effect on among the three, and a test that switching it
// off changes the HDR image (frame.exr) only where it should: motion blur nowhere in a still
// frame; depth of field nowhere a pixel's circle of confusion is below kDofSharpCoc; bloom nowhere
// with the threshold above the image's maximum, and only within its reach of the pixels above it.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "renderer/frame.h"
#include "support/effects.h"
#include "support/png.h"
#include "support/quad_mesh.h"
#include "support/reduced_street.h"

using namespace cf::render;
using cf::render::testing::reducedStreet;
using cf::render::testing::smallFrame;

namespace {

enum class Effect { kNone, kMotionBlur, kDof, kBloom };

// The small frame with only `e` on among the forward pass's and the post chain's effects
// (tests/support/effects.h), so the golden images show this effect alone.
RenderOptions only(Effect e) {
    RenderOptions o = cf::render::testing::withoutEffects(smallFrame());
    o.motionBlur = e == Effect::kMotionBlur;
    o.dof = e == Effect::kDof;
    o.bloom = e == Effect::kBloom;
    return o;
}

// Renders frames 0 … last of `scene` with `o` (the camera moved by `move` metres per frame along its
// own axes) and returns the last.
FrameResult renderFrames(const Scene& scene, const RenderOptions& o, uint64_t last = 0, glm::vec3 move = glm::vec3(0.0f)) {
    auto r = FrameRenderer::create(scene, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
    if (!r.ok()) return {};
    FrameResult out;
    for (uint64_t f = 0; f <= last; ++f) {
        Camera c = scene.cameras.front();
        c.world = glm::translate(c.world, move * static_cast<float>(f));
        auto fr = (*r)->render(f, c);
        EXPECT_TRUE(fr.ok()) << (fr.ok() ? "" : fr.error().message());
        if (!fr.ok()) return {};
        out = std::move(*fr);
    }
    return out;
}

cf::test::Rgba8Image ldrImage(const FrameResult& f) { return {f.images.width, f.images.height, f.images.ldr}; }

// Pixel p's rgb in both frames' HDR images are bit-identical.
bool sameHdr(const FrameResult& a, const FrameResult& b, size_t p) {
    for (size_t c = 0; c < 3; ++c)
        if (a.images.hdr[p * 4 + c] != b.images.hdr[p * 4 + c]) return false;
    return true;
}

size_t pixelsDiffering(const FrameResult& a, const FrameResult& b) {
    size_t n = 0;
    for (size_t p = 0; p < a.images.hdr.size() / 4; ++p) n += !sameHdr(a, b, p);
    return n;
}

const std::vector<float>& channel(const FrameResult& f, const std::string& name) {
    for (const auto& c : f.images.gbuffer)
        if (c.name == name) return c.data;
    ADD_FAILURE() << "no channel " << name;
    return f.images.gbuffer.front().data;
}

float luminance(const FrameResult& f, size_t p) {
    const float* c = &f.images.hdr[p * 4];
    return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2];
}

// The camera motion of the golden image: sideways and forwards, 0.6 m a frame (a run at 18 m/s).
const glm::vec3 kCameraMove(0.6f, 0.0f, -0.6f);

}  // namespace

// A still camera and no moving object: RT2 holds no motion, every tile's maximum is 0, and the
// gather writes every pixel as it read it — the image is bit-identical to motion blur off.
TEST(PostFx, MotionBlurLeavesAStillFrameBitIdentical) {
    const FrameResult on = renderFrames(reducedStreet(), only(Effect::kMotionBlur));
    const FrameResult off = renderFrames(reducedStreet(), only(Effect::kNone));
    ASSERT_FALSE(on.images.hdr.empty());
    EXPECT_EQ(pixelsDiffering(on, off), 0u);
    EXPECT_EQ(on.images.ldr, off.images.ldr);
}

// A moving camera: the frame after the first carries the camera's motion in RT2, and motion blur
// smears most of the image along it (the far sky, which moves less than the blur's threshold,
// and flat areas may stay).
TEST(PostFx, MotionBlurGoldenWithAMovingCamera) {
    const FrameResult on = renderFrames(reducedStreet(), only(Effect::kMotionBlur), 1, kCameraMove);
    const FrameResult off = renderFrames(reducedStreet(), only(Effect::kNone), 1, kCameraMove);
    ASSERT_FALSE(on.images.hdr.empty());
    const size_t pixels = on.images.hdr.size() / 4;
    EXPECT_GT(pixelsDiffering(on, off), pixels / 4);
    EXPECT_EQ(on.stats.gbufferHash, off.stats.gbufferHash);  // post never touches the G-buffer
    EXPECT_EQ(cf::test::checkGolden("motion_blur", ldrImage(on), 2), "");
}

namespace {

// A still camera before a static wall and a dynamic quad swinging sideways (2 m at 1 Hz: ~9 px a
// frame on screen): the only motion in RT2 is the quad's.
Scene moverScene() {
    Scene s;
    s.source = "test";
    Material wall;
    wall.name = "wall";
    wall.albedo = glm::vec3(0.5f, 0.4f, 0.3f);
    Material mover = wall;
    mover.name = "mover";
    mover.albedo = glm::vec3(0.2f, 0.6f, 0.2f);
    mover.emissive = glm::vec3(0.8f, 0.1f, 0.1f);
    s.materials = {wall, mover};
    s.meshes = {cf::render::testing::quad(20.0f, 0), cf::render::testing::quad(0.4f, 1)};
    Object w;
    w.name = "wall";
    w.mesh = 0;
    w.world = glm::translate(glm::mat4(1), glm::vec3(0, 0, -6));
    w.bakedVertexLight.assign(4, glm::vec4(0.8f, 0.8f, 0.8f, 1.0f));
    Object m;
    m.name = "mover";
    m.mesh = 1;
    m.dynamic = true;
    m.world = glm::translate(glm::mat4(1), glm::vec3(0, 0, -4));
    m.motion.amplitude = glm::vec3(2.0f, 0, 0);
    m.motion.frequency = 1.0f;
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

}  // namespace

// Object motion: the still camera's frame with a moving quad changes only within the tile
// neighbourhoods the quad's motion reaches (the tile maxima of RT2's motion, recomputed here from
// the G-buffer's motion channels, are under half a pixel everywhere else), and does change there.
TEST(PostFx, MotionBlurChangesOnlyNearTheMovingObject) {
    const Scene scene = moverScene();
    RenderOptions o = only(Effect::kMotionBlur);
    o.width = 192;
    o.height = 96;
    o.sun = false;
    RenderOptions offOptions = o;
    offOptions.motionBlur = false;
    const FrameResult on = renderFrames(scene, o, 1);
    const FrameResult off = renderFrames(scene, offOptions, 1);
    ASSERT_FALSE(on.images.hdr.empty());
    const uint32_t W = o.width, H = o.height, T = 16, tw = (W + T - 1) / T, th = (H + T - 1) / T;
    const std::vector<float>& mx = channel(on, "motion.X");
    const std::vector<float>& my = channel(on, "motion.Y");
    std::vector<float> tileMax(size_t{tw} * th, 0.0f);
    for (uint32_t y = 0; y < H; ++y)
        for (uint32_t x = 0; x < W; ++x) {
            const size_t p = size_t{y} * W + x;
            const float len = std::min(std::hypot(mx[p], my[p]) * o.motionBlurScale, o.motionBlurMax);
            float& t = tileMax[size_t{y / T} * tw + x / T];
            t = std::max(t, len);
        }
    size_t still = 0, stillChanged = 0, moving = 0, movingChanged = 0;
    for (uint32_t y = 0; y < H; ++y)
        for (uint32_t x = 0; x < W; ++x) {
            float near = 0.0f;
            for (int j = -1; j <= 1; ++j)
                for (int i = -1; i <= 1; ++i) {
                    const int tx = std::clamp(static_cast<int>(x / T) + i, 0, static_cast<int>(tw) - 1);
                    const int ty = std::clamp(static_cast<int>(y / T) + j, 0, static_cast<int>(th) - 1);
                    near = std::max(near, tileMax[static_cast<size_t>(ty) * tw + static_cast<size_t>(tx)]);
                }
            const size_t p = size_t{y} * W + x;
            if (near < 0.5f) ++still, stillChanged += !sameHdr(on, off, p);
            else ++moving, movingChanged += !sameHdr(on, off, p);
        }
    EXPECT_GT(still, size_t{W} * H / 3) << "most of the wall is far from the quad";
    EXPECT_EQ(stillChanged, 0u) << "of " << still << " pixels with no motion near them";
    EXPECT_GT(movingChanged, 50u) << "of " << moving << " pixels near the moving quad";
}

namespace {

// The documented circle of confusion (RenderOptions::aperture): pixels, + far, − near.
float circleOfConfusion(float z, const RenderOptions& o) {
    const float s = o.aperture * static_cast<float>(o.height) / 720.0f;
    const float c = z >= o.focusDistance ? s * (1.0f - o.focusDistance / z) : s * (z - o.focusDistance) / o.focusDistance;
    return std::clamp(c, -s, s);
}

// View depth of every pixel from the G-buffer's depth (sample 0) through this test's own copy of
// the camera's projection (glTF conventions; builtin:street's camera has an infinite far plane).
std::vector<float> viewDepths(const FrameResult& f, const Camera& cam) {
    const float aspect = cam.aspect > 0 ? cam.aspect : static_cast<float>(f.images.width) / static_cast<float>(f.images.height);
    const glm::mat4 proj = cam.zfar > 0 ? glm::perspective(cam.yfov, aspect, cam.znear, cam.zfar)
                                        : glm::infinitePerspective(cam.yfov, aspect, cam.znear);
    const glm::mat4 inv = glm::inverse(proj);
    const std::vector<float>& d = channel(f, "depth");
    std::vector<float> z(d.size());
    for (size_t i = 0; i < d.size(); ++i) {
        if (d[i] >= 1.0f) {
            z[i] = 1e6f;
            continue;
        }
        const glm::vec4 h = inv * glm::vec4(0.0f, 0.0f, 2.0f * d[i] - 1.0f, 1.0f);
        z[i] = -h.z / h.w;
    }
    return z;
}

}  // namespace

// In-focus pixels (|CoC| below kDofSharpCoc, with a margin for the depth's rounding) are the
// image without depth of field bit for bit; most well-out-of-focus pixels with something to blur
// change.
TEST(PostFx, DepthOfFieldChangesOnlyOutOfFocusPixels) {
    // A wide aperture: at 96 lines the default's circles (3 px at 720) would all be under a pixel.
    RenderOptions o = only(Effect::kDof);
    o.aperture = 24.0f;
    const FrameResult on = renderFrames(reducedStreet(), o);
    const FrameResult off = renderFrames(reducedStreet(), only(Effect::kNone));
    ASSERT_FALSE(on.images.hdr.empty());
    const std::vector<float> z = viewDepths(on, reducedStreet().cameras.front());
    size_t sharp = 0, sharpChanged = 0, blurred = 0, blurredChanged = 0;
    for (size_t p = 0; p < z.size(); ++p) {
        const float coc = std::abs(circleOfConfusion(z[p], o));
        if (coc < 0.45f) {
            ++sharp;
            sharpChanged += !sameHdr(on, off, p);
        } else if (coc > 1.5f && z[p] < 1e5f) {  // the sky is one colour: blurred, it stays
            ++blurred;
            blurredChanged += !sameHdr(on, off, p);
        }
    }
    EXPECT_GT(sharp, z.size() / 20) << "the default focus leaves part of the street sharp";
    EXPECT_EQ(sharpChanged, 0u) << "of " << sharp << " in-focus pixels";
    EXPECT_GT(blurred, z.size() / 20);
    EXPECT_GT(blurredChanged, blurred / 2) << "of " << blurred << " out-of-focus pixels";
    EXPECT_EQ(cf::test::checkGolden("dof", ldrImage(on), 2), "");
}

// With the threshold above the image's brightest pixel the bright pass is 0 everywhere, so is
// every level, and the composite adds 0: the image is bloom off's bit for bit.
TEST(PostFx, BloomAboveTheImagesMaximumChangesNothing) {
    const FrameResult off = renderFrames(reducedStreet(), only(Effect::kNone));
    ASSERT_FALSE(off.images.hdr.empty());
    float brightest = 0.0f;
    for (size_t p = 0; p < off.images.hdr.size() / 4; ++p) brightest = std::max(brightest, luminance(off, p));
    RenderOptions o = only(Effect::kBloom);
    o.bloomThreshold = brightest * 1.01f + 1e-3f;
    o.bloomIntensity = 4.0f;
    const FrameResult on = renderFrames(reducedStreet(), o);
    EXPECT_EQ(pixelsDiffering(on, off), 0u);
    // Just under the maximum, the brightest pixels bloom.
    o.bloomThreshold = brightest * 0.5f;
    EXPECT_GT(pixelsDiffering(renderFrames(reducedStreet(), o), off), 0u);
}

namespace {

// A dim wall filling a wide view and, at its left end, a small emissive patch far above the bloom
// threshold: the only light that can bloom.
Scene patchScene() {
    Scene s;
    s.source = "test";
    Material wall;
    wall.name = "wall";
    wall.albedo = glm::vec3(0.5f);
    Material patch;
    patch.name = "patch";
    patch.albedo = glm::vec3(0.0f);
    patch.emissive = glm::vec3(40.0f);
    s.materials = {wall, patch};
    s.meshes = {cf::render::testing::quad(40.0f, 0), cf::render::testing::quad(0.15f, 1)};
    Object w;
    w.name = "wall";
    w.mesh = 0;
    w.world = glm::translate(glm::mat4(1), glm::vec3(0, 0, -6.0f));
    w.bakedVertexLight.assign(4, glm::vec4(0.3f, 0.3f, 0.3f, 1.0f));
    Object p;
    p.name = "patch";
    p.mesh = 1;
    p.world = glm::translate(glm::mat4(1), glm::vec3(-7.5f, 0, -5.9f));
    p.bakedVertexLight.assign(4, glm::vec4(0.0f));
    s.objects = {w, p};
    Camera c;
    c.name = "test";
    c.yfov = 0.6f;
    c.znear = 0.5f;
    c.zfar = 50.0f;
    s.cameras = {c};
    return s;
}

}  // namespace

// Light spreads only from the pixels above the threshold: every pixel further than the chain's
// reach from all of them is unchanged bit for bit, and the ones next to the patch are brighter.
// The reach, per axis: the 1/16 level's blur (4 texels of 16 px), plus each level's bright pass or
// tent and upsample (at most 1.5 + 1 texels per level: 2.5 · (2 + 4 + 8 + 16) px) — 139 px at
// most; 160 is used.
TEST(PostFx, BloomSpreadsOnlyFromPixelsAboveTheThreshold) {
    const Scene scene = patchScene();
    RenderOptions o = only(Effect::kBloom);
    o.width = 480;
    o.height = 64;
    o.sun = false;
    o.bloomThreshold = 2.0f;  // RT0 holds at most 4 (8 bits of radiance / 4): the patch saturates it
    o.bloomIntensity = 1.0f;
    RenderOptions offOptions = o;
    offOptions.bloom = false;
    const FrameResult on = renderFrames(scene, o);
    const FrameResult off = renderFrames(scene, offOptions);
    ASSERT_FALSE(on.images.hdr.empty());
    const int W = static_cast<int>(o.width), H = static_cast<int>(o.height);
    int brightMaxX = -1;
    size_t bright = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            if (luminance(off, static_cast<size_t>(y * W + x)) > o.bloomThreshold) brightMaxX = std::max(brightMaxX, x), ++bright;
    ASSERT_GT(bright, 0u) << "the patch must be above the threshold";
    ASSERT_LT(brightMaxX + 160, W) << "the patch must leave pixels out of the bloom's reach";
    size_t far = 0, farChanged = 0, nearBrighter = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const size_t p = static_cast<size_t>(y * W + x);
            if (x > brightMaxX + 160) ++far, farChanged += !sameHdr(on, off, p);
            else if (x > brightMaxX && x <= brightMaxX + 8) nearBrighter += luminance(on, p) > luminance(off, p);
        }
    EXPECT_GT(far, 0u);
    EXPECT_EQ(farChanged, 0u) << "of " << far << " pixels beyond the bloom's reach";
    EXPECT_GT(nearBrighter, static_cast<size_t>(H) * 4) << "the pixels beside the patch glow";
}

// The golden image: builtin:street (reduced) with bloom only, a lower threshold and a stronger
// bloom than the defaults so it shows at this size: the street lights' lamps and the sunlit walls glow.
TEST(PostFx, BloomGolden) {
    RenderOptions o = only(Effect::kBloom);
    o.bloomThreshold = 1.0f;
    o.bloomIntensity = 0.6f;
    const FrameResult on = renderFrames(reducedStreet(), o);
    const FrameResult off = renderFrames(reducedStreet(), only(Effect::kNone));
    ASSERT_FALSE(on.images.hdr.empty());
    EXPECT_GT(pixelsDiffering(on, off), 0u);
    EXPECT_EQ(cf::test::checkGolden("bloom", ldrImage(on), 2), "");
}

// The post chain's options out of range are usage errors, not crashes.
TEST(PostFx, BadPostOptionsAreErrors) {
    auto bad = [](auto set) {
        RenderOptions o = smallFrame();
        set(o);
        auto r = FrameRenderer::create(reducedStreet(), o);
        return !r.ok() && r.error().code == cf::ExitCode::kUsage;
    };
    EXPECT_TRUE(bad([](RenderOptions& o) { o.motionBlurScale = -1.0f; }));
    EXPECT_TRUE(bad([](RenderOptions& o) { o.motionBlurMax = NAN; }));
    EXPECT_TRUE(bad([](RenderOptions& o) { o.focusDistance = 0.0f; }));
    EXPECT_TRUE(bad([](RenderOptions& o) { o.aperture = 100.0f; }));
    EXPECT_TRUE(bad([](RenderOptions& o) { o.bloomThreshold = -0.5f; }));
    EXPECT_TRUE(bad([](RenderOptions& o) { o.bloomIntensity = INFINITY; }));
}

// The whole chain on, the camera moving (every pass does its full work): the same image for any
// SPU count and command allocator; the HDR passes sit between the resolve and the exposure.
TEST(PostFx, BitIdenticalForAnySpuCountAndAllocator) {
    const RenderOptions base = smallFrame();
    const FrameResult ref = renderFrames(reducedStreet(), base, 1, kCameraMove);
    ASSERT_FALSE(ref.images.hdr.empty());
    std::vector<std::string> names;
    for (const PassStats& p : ref.stats.passes) names.push_back(p.name);
    const auto at = [&](const char* n) { return std::find(names.begin(), names.end(), n) - names.begin(); };
    ASSERT_LT(at("bloom"), static_cast<long>(names.size()));
    EXPECT_LT(at("resolve"), at("motion blur"));
    EXPECT_LT(at("motion blur"), at("depth of field"));
    EXPECT_LT(at("depth of field"), at("bloom"));
    EXPECT_LT(at("bloom"), at("exposure"));
    for (int spus : {1, 6})
        for (auto kind : {cf::alloc::StrategyKind::kFencedBlocks, cf::alloc::StrategyKind::kRing}) {
            RenderOptions o = base;
            o.spus = spus;
            o.allocator = kind;
            const FrameResult f = renderFrames(reducedStreet(), o, 1, kCameraMove);
            EXPECT_EQ(f.images.hdr, ref.images.hdr) << spus << " SPUs";
            EXPECT_EQ(f.stats.imageHash, ref.stats.imageHash) << spus << " SPUs";
        }
}
