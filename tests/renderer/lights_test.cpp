// The light passes proven against the brute-force reference: the optimised frame (stencil
// volumes, depth bounds, occlusion queries driving conditional rendering, small lights without
// the stencil pass) matches every light drawn as a full-screen pass, while shading far fewer
// light fragments; each optimisation on its own changes the work and not the image.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "renderer/bake.h"
#include "renderer/frame.h"
#include "renderer/street.h"
#include "support/frame_compare.h"
#include "support/reduced_street.h"

#include <glm/gtc/matrix_transform.hpp>

using namespace cf::render;

namespace {

using cf::render::testing::differingPixels;

const Scene& street() { return cf::render::testing::reducedStreet(); }
RenderOptions small() {
    RenderOptions o = cf::render::testing::smallFrame();
    o.sun = false;  // the lights alone: the reference also replaces the sun's passes (sun_test.cpp)
    // FrameImages::hdr as the light accumulation resolved: the HDR post chain off (post_fx_test.cpp).
    o.motionBlur = o.dof = o.bloom = false;
    return o;
}

FrameResult render(const RenderOptions& o) {
    auto r = FrameRenderer::create(street(), o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
    auto f = (*r)->render(2, street().cameras[0]);
    EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message());
    return std::move(*f);
}

const PassStats& lightsPass(const FrameResult& f) {
    for (const PassStats& p : f.stats.passes)
        if (p.name == "lights") return p;
    ADD_FAILURE() << "no lights pass";
    return f.stats.passes.front();
}


}  // namespace

// The tolerance. Without MSAA, at most 0.1 % of the pixels may differ by more than one 8-bit
// step: where both frames shade a pixel they add the same values in the same order. With 2×
// MSAA, at most 3 %: the light program runs once per pixel and writes the average of its samples
// to the samples the volume covers, so at a geometry edge where one sample lies in front of the
// volume (unlit) the optimised pixel keeps half the light the full-screen pass gives it — the
// trade Killzone 2 made (seed notes, MSAA paragraphs).
TEST(Lights, OptimisedFrameMatchesTheBruteForceReference) {
    RenderOptions o = small();
    o.msaa = 1;
    const size_t pixels = size_t{o.width} * o.height;
    {
        const FrameResult opt1 = render(o);
        o.reference = true;
        const FrameResult ref1 = render(o);
        const size_t bad = differingPixels(opt1, ref1, 1.0f);
        EXPECT_LE(bad, pixels / 1000) << bad << " of " << pixels << " pixels differ without MSAA";
    }
    o = small();
    const FrameResult opt = render(o);
    o.reference = true;
    const FrameResult ref = render(o);
    const size_t bad = differingPixels(opt, ref, 1.0f);
    EXPECT_LE(bad, pixels * 3 / 100) << bad << " of " << pixels << " pixels differ with 2x MSAA";
    // The lights do something: the frame with lights is not the frame without them.
    RenderOptions none = small();
    none.lights = false;
    EXPECT_GT(differingPixels(opt, render(none), 1.0f), pixels / 10);
    // And the optimised frame shades far fewer light fragments.
    const uint64_t shadedOpt = lightsPass(opt).fragmentsShaded, shadedRef = lightsPass(ref).fragmentsShaded;
    EXPECT_LT(shadedOpt * 4, shadedRef) << shadedOpt << " vs " << shadedRef;
    EXPECT_EQ(ref.stats.lights.fullScreen, ref.stats.lights.total);
    EXPECT_GT(opt.stats.lights.stencil, 0u);
    EXPECT_GT(opt.stats.lights.depthBoundsOnly, 0u);
    EXPECT_GT(opt.stats.lights.culled, 0u);
    EXPECT_GT(lightsPass(opt).rejectedDepthBounds, 0u);
    EXPECT_GT(lightsPass(opt).rejectedStencil, 0u);
    // Shadow-casting spots render shadow maps (in both frames: the reference filters every sample
    // with all 12 taps, the optimised frame distributes them over the samples).
    EXPECT_GT(opt.stats.lights.shadowed, 0u);
    EXPECT_GT(opt.stats.lights.shadowCasters, 0u);
    EXPECT_EQ(opt.stats.lights.shadowed, ref.stats.lights.shadowed);
}

TEST(Lights, ShadowsDarkenWhatTheCastersHide) {
    RenderOptions o = small();
    o.msaa = 1;
    const FrameResult with = render(o);
    o.shadows = false;
    const FrameResult without = render(o);
    EXPECT_EQ(without.stats.lights.shadowed, 0u);
    // Shadows only take light away.
    size_t darker = 0, brighter = 0;
    for (size_t i = 0; i < with.images.hdr.size(); i += 4) {
        const float a = with.images.hdr[i] + with.images.hdr[i + 1] + with.images.hdr[i + 2];
        const float b = without.images.hdr[i] + without.images.hdr[i + 1] + without.images.hdr[i + 2];
        darker += a < b - 1e-4f;
        brighter += a > b + 1e-4f;
    }
    EXPECT_GT(darker, 0u);
    EXPECT_EQ(brighter, 0u);
}

// Each switch off: more work (or different work), the same image within the same tolerance.
TEST(Lights, EachOptimisationChangesWorkNotTheImage) {
    const RenderOptions base = small();
    const FrameResult all = render(base);
    const size_t pixels = size_t{base.width} * base.height;
    struct Switch {
        const char* name;
        bool RenderOptions::*flag;
    };
    for (const Switch& s : {Switch{"stencil", &RenderOptions::lightStencil}, Switch{"depth bounds", &RenderOptions::lightDepthBounds},
                            Switch{"queries", &RenderOptions::lightQueries}}) {
        RenderOptions o = base;
        o.*(s.flag) = false;
        const FrameResult f = render(o);
        EXPECT_LE(differingPixels(all, f, 1.0f), pixels * 3 / 100) << s.name;
        const PassStats& a = lightsPass(all);
        const PassStats& b = lightsPass(f);
        EXPECT_NE(a.samplesTested + a.fragmentsShaded, b.samplesTested + b.fragmentsShaded) << s.name << ": no change in work";
        if (s.flag == &RenderOptions::lightDepthBounds) {
            EXPECT_EQ(b.rejectedDepthBounds, 0u);
            EXPECT_GT(b.fragmentsShaded, a.fragmentsShaded);
        }
        if (s.flag == &RenderOptions::lightStencil) {
            EXPECT_EQ(f.stats.lights.stencil, 0u);
            EXPECT_GT(b.fragmentsShaded, a.fragmentsShaded);
        }
        if (s.flag == &RenderOptions::lightQueries) {
            EXPECT_EQ(f.stats.lights.skippedByQuery, 0u);
        }
    }
    // Small lights without the stencil pass: forcing the stencil pass on every light changes the
    // work (a mark pass per light) and not the image.
    RenderOptions o = base;
    o.smallLightFraction = 0.0f;
    const FrameResult f = render(o);
    EXPECT_EQ(f.stats.lights.depthBoundsOnly, 0u);
    EXPECT_LE(differingPixels(all, f, 1.0f), pixels * 3 / 100);
}

TEST(Lights, BitIdenticalForAnySpuCount) {
    RenderOptions o = small();
    o.spus = 1;
    const FrameResult a = render(o);
    o.spus = 6;
    const FrameResult b = render(o);
    EXPECT_EQ(a.stats.imageHash, b.stats.imageHash);
    EXPECT_EQ(a.stats.gbufferHash, b.stats.gbufferHash);
}

// A Frankenstein light in the stencil mode: the point part outside the inner cone and the
// shadowed spot part composed with two stencil bits match the brute-force passes exactly
// (without MSAA), and the stencil is clear again afterwards (a second identical light adds the
// same light again: the image is the one with the intensity doubled).
TEST(Lights, FrankensteinStencilCompositionMatchesTheReference) {
    Scene s;
    s.source = "test";
    Material m;
    m.albedo = glm::vec3(0.6f);
    s.materials = {m};
    Mesh wall;
    wall.positions = {{-10, -10, 0}, {10, -10, 0}, {10, 10, 0}, {-10, 10, 0}};
    wall.normals.assign(4, glm::vec3(0, 0, 1));
    wall.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    wall.tangents.assign(4, glm::vec4(1, 0, 0, 1));
    wall.indices = {0, 1, 2, 0, 2, 3};
    wall.computeBounds();
    Mesh box = wall;  // a small quad in front of the wall: it casts a shadow
    for (glm::vec3& p : box.positions) p *= 0.08f;
    box.computeBounds();
    s.meshes = {wall, box};
    Object w;
    w.mesh = 0;
    w.world = glm::translate(glm::mat4(1), glm::vec3(0, 0, -20));
    w.bakedVertexLight.assign(4, glm::vec4(0.1f, 0.1f, 0.1f, 1.0f));
    Object b;
    b.mesh = 1;
    b.world = glm::translate(glm::mat4(1), glm::vec3(0.3f, 0.2f, -18.5f));
    b.bakedVertexLight.assign(4, glm::vec4(0.1f, 0.1f, 0.1f, 1.0f));
    s.objects = {w, b};
    Light l;
    l.type = LightType::kFrankenstein;
    l.position = glm::vec3(0, 0, -16.5f);
    l.direction = glm::vec3(0, 0, -1);
    l.range = 6.0f;
    l.innerCone = 0.25f;
    l.outerCone = 0.4f;
    l.intensity = 3.0f;
    l.castsShadows = true;
    l.minShadowSize = 0.01f;
    s.lights = {l};
    Camera c;
    c.yfov = 1.0f;
    c.znear = 0.5f;
    c.zfar = 100.0f;
    s.cameras = {c};
    auto run = [&](RenderOptions o) {
        auto r = FrameRenderer::create(s, o);
        EXPECT_TRUE(r.ok());
        auto f = (*r)->render(0, s.cameras[0]);
        EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message());
        return std::move(*f);
    };
    RenderOptions o = small();
    o.msaa = 1;
    const FrameResult opt = run(o);
    EXPECT_EQ(opt.stats.lights.stencil, 1u);
    EXPECT_EQ(opt.stats.lights.shadowed, 1u);
    EXPECT_GT(lightsPass(opt).rejectedStencil, 0u);
    o.reference = true;
    const FrameResult ref = run(o);
    EXPECT_EQ(differingPixels(opt, ref, 1.0f), 0u);
    // The light lights something, and its shadow darkens something it lights.
    RenderOptions noLight = small();
    noLight.msaa = 1;
    noLight.lights = false;
    EXPECT_GT(differingPixels(opt, run(noLight), 1.0f), 100u);
    RenderOptions noShadow = small();
    noShadow.msaa = 1;
    noShadow.shadows = false;
    EXPECT_GT(differingPixels(opt, run(noShadow), 1.0f), 0u);
    // Two copies of the light: the stencil left by the first does not mask the second.
    s.lights.push_back(l);
    RenderOptions two = small();
    two.msaa = 1;
    const FrameResult twice = run(two);
    s.lights.pop_back();
    s.lights[0].intensity *= 2.0f;
    const FrameResult doubled = run(two);
    EXPECT_LE(differingPixels(twice, doubled, 1.0f), size_t{two.width} * two.height / 100);
}
