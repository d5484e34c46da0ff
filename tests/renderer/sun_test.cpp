// The sun on the built-in level (reduced): stable cascades do not shimmer — sub-texel camera moves
// and small turns in place leave every cascade's shadow map bit-identical — while the unstable
// fit re-samples its maps on every move; the mask and the cascades' depth bounds change the work,
// not the image.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "passes/passes.h"
#include "programs.h"
#include "renderer/bake.h"
#include "renderer/frame.h"
#include "renderer/street.h"
#include "support/quad_mesh.h"
#include "support/frame_compare.h"
#include "support/reduced_street.h"
#include "sun_cascades.h"

namespace cf::render {
namespace {

using cf::render::testing::differingPixels;
using cf::render::testing::meanDiff;
static_assert(cf::render::testing::kRt0Scale == kAccumScale);

const Scene& street() { return cf::render::testing::reducedStreet(); }
RenderOptions small() {
    RenderOptions o = cf::render::testing::smallFrame();
    // FrameImages::hdr as the light accumulation resolved: the HDR post chain off (post_fx_test.cpp).
    o.motionBlur = o.dof = o.bloom = false;
    return o;
}

FrameResult renderFrame(const Scene& scene, const RenderOptions& o, const Camera& camera) {
    auto r = FrameRenderer::create(scene, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
    if (!r.ok()) return {};
    auto f = (*r)->render(0, camera);
    EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message());
    return f.ok() ? std::move(*f) : FrameResult{};
}
FrameStats renderStats(const RenderOptions& o, const Camera& camera) { return renderFrame(street(), o, camera).stats; }

// The sun's passes (the mask, each cascade's map and shading) summed.
PassStats sunPasses(const FrameStats& s) {
    PassStats sum;
    int n = 0;
    for (const PassStats& p : s.passes) {
        if (p.name.rfind("sun", 0) != 0) continue;
        ++n;
        sum.fragmentsShaded += p.fragmentsShaded;
        sum.rejectedStencil += p.rejectedStencil;
        sum.rejectedDepthBounds += p.rejectedDepthBounds;
        sum.samplesTested += p.samplesTested;
    }
    EXPECT_GT(n, 0) << "no sun pass";
    return sum;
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
    auto sunPass = sunPasses;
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

// The brute-force reference (RenderOptions::reference): every cascade's pass on every pixel, no
// mask, no depth bounds, no caster culling, every sample all of its cascade's taps, full MSAA. The
// optimised sun matches it with the lights' tolerance rules (lights_test.cpp): at 1× at most 0.1 %
// of the pixels may differ by more than one 8-bit step, at 2× at most 3 %. At 2× the optimised
// frame gives each sample half of its cascade's taps (PCF across the samples): where a pixel's
// samples agree that is the full PCF (PcfSplitAmongSamplesEqualsFullPcfOffEdges); where they do
// not — geometry edges, and penumbrae on surfaces at a slant, whose two samples lie far apart in
// the map — the frames differ, by more than four steps on at most 1 % of the pixels and on average
// by less than 8 % of the sun's light. The cascades' passes (every sun pass but the mask, which
// only marks stencil) shade at least 3× fewer fragments. The lights are off (their reference is
// lights_test.cpp's).
TEST(Sun, OptimisedSunMatchesTheBruteForceReference) {
    RenderOptions o = small();
    o.lights = false;
    const Camera cam = street().cameras[0];
    const size_t pixels = size_t{o.width} * o.height;
    o.msaa = 1;
    RenderOptions r = o;
    r.reference = true;
    const FrameResult opt1 = renderFrame(street(), o, cam), ref1 = renderFrame(street(), r, cam);
    EXPECT_LE(differingPixels(opt1, ref1, 1.0f), pixels / 1000);
    RenderOptions none = o;
    none.sun = false;
    EXPECT_GT(differingPixels(opt1, renderFrame(street(), none, cam), 1.0f), pixels / 10) << "the sun lights a tenth of the view";

    o.msaa = r.msaa = 2;
    o.sunMsaa = RenderOptions::SunMsaa::kFull;
    const FrameResult opt2 = renderFrame(street(), o, cam), ref2 = renderFrame(street(), r, cam);
    RenderOptions noSun2 = o;
    noSun2.sun = false;
    const FrameResult dark2 = renderFrame(street(), noSun2, cam);
    EXPECT_LE(differingPixels(opt2, ref2, 1.0f), pixels * 3 / 100);
    EXPECT_LE(differingPixels(opt2, ref2, 4.0f), pixels / 100);
    EXPECT_LT(meanDiff(opt2, ref2), 0.08 * meanDiff(ref2, dark2));
    // The sun-lit fragments: the cascades' shading. The mask's own pass (a kill program, one
    // fragment per pixel) is counted beside it.
    uint64_t litOpt = 0, litRef = 0;
    for (const FrameStats::SunCascade& c : opt2.stats.sunCascades) litOpt += c.pixelsLit;
    for (const FrameStats::SunCascade& c : ref2.stats.sunCascades) litRef += c.pixelsLit;
    const PassStats so = sunPasses(opt2.stats), sr = sunPasses(ref2.stats);
    EXPECT_EQ(sr.fragmentsShaded, litRef);
    EXPECT_GE(litRef, 3 * litOpt) << litOpt << " sun-lit fragments vs the reference's " << litRef;
    EXPECT_LT(so.fragmentsShaded, sr.fragmentsShaded) << "the mask's pass and the cascades together";
    // The reference runs none of the optimisations: every cascade shades every pixel.
    EXPECT_EQ(sr.rejectedStencil, 0u);
    EXPECT_EQ(sr.rejectedDepthBounds, 0u);
    ASSERT_EQ(ref2.stats.sunCascades.size(), 4u);
    for (const FrameStats::SunCascade& c : ref2.stats.sunCascades) {
        EXPECT_EQ(c.pixelsLit, pixels);
        EXPECT_EQ(c.culledFrustum + c.culledReach + c.culledSize, 0u);
    }
    EXPECT_GT(so.rejectedStencil, 0u);
    EXPECT_GT(so.rejectedDepthBounds, 0u);
}

TEST(Sun, CasterCullingChangesTheWorkNotTheImage) {
    RenderOptions o = small();
    o.msaa = 1;
    const Camera cam = street().cameras[0];
    const FrameResult on = renderFrame(street(), o, cam);
    o.sunCasterCulling = false;
    const FrameResult off = renderFrame(street(), o, cam);
    EXPECT_LE(differingPixels(on, off, 1.0f), size_t{o.width} * o.height / 1000);
    uint64_t drawnOn = 0, drawnOff = 0, culledOn = 0, culledOff = 0;
    for (const FrameStats::SunCascade& c : on.stats.sunCascades) drawnOn += c.drawn, culledOn += c.culledFrustum + c.culledReach + c.culledSize;
    for (const FrameStats::SunCascade& c : off.stats.sunCascades)
        drawnOff += c.drawn, culledOff += c.culledFrustum + c.culledReach + c.culledSize;
    EXPECT_GT(culledOn, 0u);
    EXPECT_EQ(culledOff, 0u);
    EXPECT_EQ(drawnOff, drawnOn + culledOn);
}

// Reduced MSAA (one lighting equation per pixel: the closest sample's, with the samples' averaged
// albedo; shadow and sun occlusion still per sample) against full: equal wherever a pixel's
// samples agree (PcfSplitAmongSamplesEqualsFullPcfOffEdges), different where their normals,
// materials or depths differ. On this 160×96 view of the level every pixel covers many texels of
// its normal maps — reduced MSAA's worst case — and the difference stays under a sixth of the
// sun's light on average (docs/RENDERER.md "The sun").
TEST(Sun, ReducedMsaaDiffersOnlyWhereSamplesDiffer) {
    RenderOptions o = small();
    o.lights = false;
    const Camera cam = street().cameras[0];
    o.sunMsaa = RenderOptions::SunMsaa::kFull;
    const FrameResult full = renderFrame(street(), o, cam);
    o.sunMsaa = RenderOptions::SunMsaa::kReduced;
    const FrameResult reduced = renderFrame(street(), o, cam);
    for (const FrameStats::SunCascade& c : reduced.stats.sunCascades) EXPECT_TRUE(c.reduced);
    o.sun = false;
    const FrameResult dark = renderFrame(street(), o, cam);
    EXPECT_GT(differingPixels(full, reduced, 1.0f), 0u) << "the reduced mode is not in force";
    EXPECT_LT(meanDiff(full, reduced), meanDiff(full, dark) / 6.0);
}

// PCF across the MSAA samples: a cascade's taps are split among a pixel's samples, so a pixel
// whose samples agree (here: a wall square to the view, every sample at one depth) gets exactly the
// full PCF of one sample — the reference's, which gives every sample every tap. A caster in front
// of the wall throws a penumbra onto it; only the caster's silhouette has disagreeing samples.
TEST(Sun, PcfSplitAmongSamplesEqualsFullPcfOffEdges) {
    constexpr uint32_t W = 96, H = 64;
    constexpr float kWallZ = -6.0f, kCasterZ = -3.5f, kCasterHalf = 0.6f;
    const glm::vec2 casterAt(-0.4f, 0.2f);
    Scene sc;
    sc.source = "test";
    Material m;
    m.name = "grey";
    m.albedo = glm::vec3(0.6f);
    sc.materials = {m};
    sc.meshes = {cf::render::testing::quad(8.0f, 0), cf::render::testing::quad(kCasterHalf, 0)};
    for (int i = 0; i < 2; ++i) {
        Object ob;
        ob.name = i == 0 ? "wall" : "caster";
        ob.mesh = i;
        ob.world = glm::translate(glm::mat4(1), i == 0 ? glm::vec3(0, 0, kWallZ) : glm::vec3(casterAt, kCasterZ));
        ob.bakedVertexLight.assign(4, glm::vec4(0.1f, 0.1f, 0.1f, 1.0f));  // sun occlusion 1: the real-time shadow decides
        sc.objects.push_back(ob);
    }
    sc.sun.direction = glm::normalize(glm::vec3(0.35f, 0.25f, 1.0f));
    Camera cam;
    cam.name = "test";
    cam.yfov = 1.0f;
    cam.znear = 0.5f;
    cam.zfar = 50.0f;
    sc.cameras = {cam};

    RenderOptions o;
    o.width = W, o.height = H, o.msaa = 2, o.spus = 2, o.rasterThreads = 2;
    o.sunCascades = 2;  // the wall in cascade 0 (12 taps), the rest unshadowed
    o.sunMsaa = RenderOptions::SunMsaa::kFull;
    // The box resolve: each pixel's HDR value is its own samples' average (the quincunx filter
    // would mix in the neighbours', and the comparisons below are per pixel).
    o.quincunx = false;
    // FrameImages::hdr as the light accumulation resolved: the HDR post chain off (post_fx_test.cpp).
    o.motionBlur = o.dof = o.bloom = false;
    RenderOptions r = o;
    r.reference = true;
    const FrameResult split = renderFrame(sc, o, cam), all = renderFrame(sc, r, cam);
    ASSERT_FALSE(split.stats.sunCascades.empty());
    ASSERT_EQ(split.stats.sunCascades[0].taps, 12u);
    ASSERT_GT(split.stats.sunCascades[0].pixelsLit, 0u);

    // The caster's pixels on screen, widened by two pixels: its silhouette's samples disagree.
    const float t = std::tan(cam.yfov * 0.5f), aspect = static_cast<float>(W) / static_cast<float>(H);
    auto px = [&](float x) { return (x / -kCasterZ / (t * aspect) * 0.5f + 0.5f) * static_cast<float>(W); };
    auto py = [&](float y) { return (0.5f - y / -kCasterZ / t * 0.5f) * static_cast<float>(H); };
    const float x0 = px(casterAt.x - kCasterHalf) - 2, x1 = px(casterAt.x + kCasterHalf) + 2;
    const float y0 = py(casterAt.y + kCasterHalf) - 2, y1 = py(casterAt.y - kCasterHalf) + 2;
    auto lum = [](const FrameResult& f, size_t p) { return f.images.hdr[p * 4] + f.images.hdr[p * 4 + 1] + f.images.hdr[p * 4 + 2]; };
    // The wall's fully lit and fully shadowed levels, then every pixel compared with the full PCF.
    float lit = 0, dark = 1e9f;
    for (size_t p = 0; p < size_t{W} * H; ++p) lit = std::max(lit, lum(all, p)), dark = std::min(dark, lum(all, p));
    ASSERT_GT(lit, dark + 0.1f) << "the caster throws no shadow";
    const float tol = kAccumScale / 255.0f + 1e-6f;
    auto onEdge = [&](uint32_t x, uint32_t y) {
        const float cx = static_cast<float>(x) + 0.5f, cy = static_cast<float>(y) + 0.5f;
        return cx >= x0 && cx <= x1 && cy >= y0 && cy <= y1;  // the caster and its silhouette
    };
    auto differs = [&](const FrameResult& f, bool edge) {
        size_t n = 0;
        for (uint32_t y = 0; y < H; ++y)
            for (uint32_t x = 0; x < W; ++x) {
                if (onEdge(x, y) != edge) continue;
                const size_t p = size_t{y} * W + x;
                for (int c = 0; c < 3; ++c)
                    if (std::abs(f.images.hdr[p * 4 + c] - all.images.hdr[p * 4 + c]) > tol) {
                        ++n;
                        break;
                    }
            }
        return n;
    };
    auto differsOffEdge = [&](const FrameResult& f) { return differs(f, false); };
    auto differsOnEdge = [&](const FrameResult& f) { return differs(f, true); };
    size_t compared = 0, penumbra = 0;
    for (uint32_t y = 0; y < H; ++y)
        for (uint32_t x = 0; x < W; ++x) {
            if (onEdge(x, y)) continue;
            ++compared;
            const float l = lum(all, size_t{y} * W + x);
            penumbra += l > dark + 0.05f && l < lit - 0.05f;
        }
    EXPECT_GT(compared, size_t{W} * H / 2);
    EXPECT_GE(penumbra, 20u) << "the test needs a penumbra: partial PCF results to compare";
    const size_t differ = differsOffEdge(split);
    EXPECT_EQ(differ, 0u) << differ << " of " << compared << " off-edge pixels differ from full PCF";
    o.sunMsaa = RenderOptions::SunMsaa::kReduced;
    const FrameResult reduced = renderFrame(sc, o, cam);
    o.sunMsaa = RenderOptions::SunMsaa::kFull;

    // gbuffer.exr's sun.shadow (RenderOptions::sunShadowLayer): each pixel's sample-0 sun
    // visibility. It leaves the image as it is, and with every tap on sample 0 (the reference) it
    // is what the image shows: off the edges, (shadowed − no sun) / (unshadowed − no sun), the
    // unshadowed frame's caster casting nothing.
    o.sunShadowLayer = true;
    EXPECT_EQ(renderFrame(sc, o, cam).stats.imageHash, split.stats.imageHash);
    r.sunShadowLayer = true;
    const FrameResult layered = renderFrame(sc, r, cam);
    EXPECT_EQ(layered.stats.imageHash, all.stats.imageHash);
    const std::vector<float>* vis = nullptr;
    for (const auto& c : layered.images.gbuffer)
        if (c.name == "sun.shadow") vis = &c.data;
    ASSERT_NE(vis, nullptr) << "no sun.shadow channel";
    Scene open = sc;
    open.objects[1].castsShadows = false;
    RenderOptions plain = o;
    plain.sunShadowLayer = false;
    const FrameResult unshadowed = renderFrame(open, plain, cam);
    plain.sun = false;
    const FrameResult noSun = renderFrame(sc, plain, cam);
    size_t checked = 0, partial = 0, wrong = 0;
    for (uint32_t y = 0; y < H; ++y)
        for (uint32_t x = 0; x < W; ++x) {
            if (onEdge(x, y)) continue;
            const size_t p = size_t{y} * W + x;
            const float range = lum(unshadowed, p) - lum(noSun, p);
            if (range < 0.3f) continue;  // too little sun for the ratio to say much
            const float ratio = (lum(layered, p) - lum(noSun, p)) / range;
            const float v = (*vis)[p];
            ++checked;
            partial += v > 0.05f && v < 0.95f;
            wrong += std::abs(ratio - v) > 6.0f * kAccumScale / 255.0f / range + 2.0f / 255.0f;
        }
    EXPECT_GT(checked, size_t{W} * H / 3);
    EXPECT_GE(partial, 10u);
    EXPECT_EQ(wrong, 0u) << wrong << " of " << checked << " pixels' sun.shadow disagrees with their light";
    EXPECT_EQ(differsOffEdge(reduced), 0u) << "reduced MSAA differs from full where the samples agree";
    EXPECT_GT(differsOnEdge(reduced), 0u) << "reduced MSAA equals full at the caster's silhouette too";
}

}  // namespace
}  // namespace cf::render
