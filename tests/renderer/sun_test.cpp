// The sun on the built-in level (reduced): stable cascades do not shimmer — sub-texel camera moves
// and small turns in place leave every cascade's shadow map bit-identical — while the unstable
// fit re-samples its maps on every move; the mask and the cascades' depth bounds change the work,
// not the image.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "passes/passes.h"
#include "renderer/bake.h"
#include "renderer/frame.h"
#include "renderer/street.h"
#include "support/reduced_street.h"
#include "sun_cascades.h"

namespace cf::render {
namespace {

const Scene& street() { return cf::render::testing::reducedStreet(); }
RenderOptions small() { return cf::render::testing::smallFrame(); }

FrameStats renderStats(const RenderOptions& o, const Camera& camera) {
    auto r = FrameRenderer::create(street(), o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
    auto f = (*r)->render(0, camera);
    EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message());
    return f->stats;
}

std::vector<uint64_t> mapHashes(const FrameStats& s) {
    std::vector<uint64_t> h;
    for (const FrameStats::SunCascade& c : s.sunCascades)
        if (c.mapSize > 0) h.push_back(c.mapHash);
    return h;
}

// The largest move that keeps every stable cascade's sphere centre in its texel (so its snapped
// origin, and its map, stay put), from the fit the renderer makes.
float roomInTexel(const RenderOptions& o, const Camera& camera) {
    const std::vector<float> z = cascadeSplits(o.sunCascades, camera.znear, o.sunDistance, o.sunLambda);
    float room = 1e9f;
    for (uint32_t i = 0; i + 1 < o.sunCascades; ++i) {
        const CascadeFit f = fitCascade(camera, static_cast<float>(o.width) / static_cast<float>(o.height), z[i], z[i + 1],
                                        street().sun.direction, sunSceneBounds(street()), sunCascadeMapSize(i), true);
        for (int k = 0; k < 2; ++k) {
            const float c = glm::dot(f.axes[k], f.centre) / f.texel;
            const float frac = c - std::floor(c);
            room = std::min(room, std::min(frac, 1.0f - frac) * f.texel);
        }
    }
    return room;
}

TEST(Sun, StableCascadesDoNotShimmerAndUnstableOnesDo) {
    RenderOptions o = small();
    o.sunMapsReadBack = true;
    o.sunCasterCulling = false;  // culling follows the camera's frustum: the same casters in every map
    const Camera base = street().cameras[0];
    const float room = roomInTexel(o, base);
    ASSERT_GT(room, 1e-5f) << "the camera sits on a texel boundary: pick another";
    const glm::vec3 right(base.world[0]), up(base.world[1]);
    std::vector<Camera> moves;
    for (const glm::vec3 d : {right, up, -right}) {
        Camera c = base;
        c.world = glm::translate(glm::mat4(1), d * (0.5f * room)) * base.world;
        moves.push_back(c);
    }
    {
        // A turn in place: the sphere centre (within the sun distance) moves less than `room`.
        Camera c = base;
        const float angle = 0.5f * room / o.sunDistance;
        c.world = base.world * glm::rotate(glm::mat4(1), angle, glm::vec3(0, 1, 0));
        moves.push_back(c);
    }
    const std::vector<uint64_t> stable0 = mapHashes(renderStats(o, base));
    ASSERT_EQ(stable0.size(), 3u);
    for (const Camera& c : moves) EXPECT_EQ(mapHashes(renderStats(o, c)), stable0) << "a sub-texel move changed a stable map";

    o.sunStable = false;
    const std::vector<uint64_t> unstable0 = mapHashes(renderStats(o, base));
    int changed = 0;
    for (const Camera& c : moves) {
        const std::vector<uint64_t> h = mapHashes(renderStats(o, c));
        for (size_t i = 0; i < h.size(); ++i) changed += h[i] != unstable0[i];
    }
    EXPECT_GE(changed, static_cast<int>(moves.size())) << "the unstable fit should re-sample its maps as the camera moves";
}

TEST(Sun, TheMaskAndTheDepthBoundsChangeTheWorkNotTheImage) {
    RenderOptions o = small();
    o.msaa = 1;  // at 1×, every pixel's samples share one cascade: the images are equal bit for bit
    const Camera cam = street().cameras[0];
    const FrameStats on = renderStats(o, cam);
    auto sunPass = [](const FrameStats& s) {
        for (const PassStats& p : s.passes)
            if (p.name == "sun") return p;
        ADD_FAILURE() << "no sun pass";
        return PassStats{};
    };
    ASSERT_EQ(on.sunCascades.size(), 4u);
    EXPECT_GT(sunPass(on).fragmentsShaded, 0u);
    // Without the mask the cascades shade the pixels it would have rejected (the sky, surfaces
    // facing away from the sun); without depth bounds every cascade's program runs on every
    // pixel and rejects the other cascades' samples itself.
    const PassStats withAll = sunPass(on);
    EXPECT_GT(withAll.rejectedStencil, 0u);
    EXPECT_GT(withAll.rejectedDepthBounds, 0u);
    RenderOptions noMask = o;
    noMask.sunMask = false;
    const FrameStats offMask = renderStats(noMask, cam);
    EXPECT_EQ(offMask.imageHash, on.imageHash);
    EXPECT_EQ(sunPass(offMask).rejectedStencil, 0u);
    // The mask's own pass shades one fragment per pixel; the cascades shade more without it.
    EXPECT_GT(sunPass(offMask).fragmentsShaded, withAll.fragmentsShaded - uint64_t{o.width} * o.height);
    RenderOptions noBounds = o;
    noBounds.sunDepthBounds = false;
    const FrameStats offBounds = renderStats(noBounds, cam);
    EXPECT_EQ(offBounds.imageHash, on.imageHash);
    EXPECT_EQ(sunPass(offBounds).rejectedDepthBounds, 0u);
    EXPECT_GT(sunPass(offBounds).fragmentsShaded, withAll.fragmentsShaded);
    // And the sun is there: without it the image differs.
    RenderOptions noSun = o;
    noSun.sun = false;
    EXPECT_NE(renderStats(noSun, cam).imageHash, on.imageHash);
}

TEST(Sun, LightningFlashesTheSunOverFrames) {
    // builtin:street's first flash starts at 0.2 s: frame 7 at 30 fps is 1/30 s into it, the sun
    // at 1 + peak · e^(−(1/30) / (duration / 4)) times its intensity and a different image;
    // before it (frame 3) the frame is the one without lightning.
    const Scene& s = street();
    ASSERT_FALSE(s.sun.flashes.empty());
    RenderOptions o = small();
    RenderOptions flashing = o;
    flashing.lightning = true;
    auto frameAt = [&](const RenderOptions& opt, uint64_t frame) {
        auto r = FrameRenderer::create(s, opt);
        EXPECT_TRUE(r.ok());
        auto f = (*r)->render(frame, s.cameras[0], false);
        EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message());
        return f->stats;
    };
    const FrameStats before = frameAt(flashing, 3), plainBefore = frameAt(o, 3);
    EXPECT_EQ(before.imageHash, plainBefore.imageHash);
    EXPECT_FLOAT_EQ(before.sunIntensity, s.sun.intensity);
    const FrameStats flash = frameAt(flashing, 7), plain = frameAt(o, 7);
    EXPECT_NE(flash.imageHash, plain.imageHash);
    const SunFlash& f = s.sun.flashes[0];
    const double into = 7.0 * o.frameSeconds - f.start;
    ASSERT_GT(into, 0.0);
    ASSERT_LT(into, f.duration);
    EXPECT_NEAR(flash.sunIntensity, s.sun.intensity * (1.0 + f.peak * std::exp(-into / (f.duration / 4.0))), 1e-4);
    EXPECT_FLOAT_EQ(plain.sunIntensity, s.sun.intensity);
}

}  // namespace
}  // namespace cf::render
