// The forward pass's transparent objects: glTF BLEND materials reach the Scene and are drawn
// blended over the lit G-buffer, sorted back to front on the SPU (not in the file's order), lit by
// their uber-lights; switching the pass off changes only their pixels; the frame stays
// bit-identical for any SPU count and allocator; a golden image.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "passes/passes.h"
#include "renderer/frame.h"
#include "renderer/gltf.h"
#include "support/effects.h"
#include "support/png.h"
#include "support/quad_mesh.h"
#include "support/reduced_street.h"

using namespace cf::render;

namespace {

using cf::render::testing::quad;

constexpr uint32_t kW = 160, kH = 96;
constexpr float kYfov = 1.0f;
constexpr float kStep = 4.0f / 255.0f;  // one 8-bit step of RT0 in radiance (kAccumScale 4)

// Unlit emissive surfaces (no lights, no sun, no ambient, not baked): a grey wall at z = −5 and
// two half-transparent quads in front of it, red at z = −3 left of centre and blue at z = −2 right
// of it; they overlap at the centre of the view. `swap`: the blue quad first in the object list.
Scene blendScene(bool swap) {
    Scene s;
    s.source = "test";
    s.ambient = glm::vec3(0.0f);
    s.sun.intensity = 0.0f;
    Material wall;
    wall.name = "wall";
    wall.albedo = glm::vec3(0.0f);
    wall.specIntensity = 0.0f;
    wall.emissive = glm::vec3(1.0f);
    Material red = wall;
    red.name = "red";
    red.emissive = glm::vec3(2.0f, 0.0f, 0.0f);
    red.alpha = 0.5f;
    red.blend = true;
    Material blue = red;
    blue.name = "blue";
    blue.emissive = glm::vec3(0.0f, 0.0f, 2.0f);
    s.materials = {wall, red, blue};
    s.meshes = {quad(4.0f, 0), quad(0.6f, 1), quad(0.6f, 2)};
    Object w, r, b;
    w.name = "wall", w.mesh = 0, w.world = glm::translate(glm::mat4(1), glm::vec3(0, 0, -5));
    r.name = "red", r.mesh = 1, r.world = glm::translate(glm::mat4(1), glm::vec3(-0.3f, 0, -3));
    b.name = "blue", b.mesh = 2, b.world = glm::translate(glm::mat4(1), glm::vec3(0.3f, 0, -2));
    r.castsShadows = b.castsShadows = false;
    s.objects = swap ? std::vector<Object>{w, b, r} : std::vector<Object>{w, r, b};
    Camera c;
    c.name = "test";
    c.yfov = kYfov;
    c.znear = 0.5f;
    c.zfar = 50.0f;
    s.cameras = {c};
    return s;
}

RenderOptions options() {
    RenderOptions o;
    o.width = kW, o.height = kH;
    o.msaa = 2;
    o.spus = 2;
    o.rasterThreads = 2;
    o.sun = false;
    return o;
}

FrameResult render(const Scene& s, const RenderOptions& o, const Camera& camera) {
    auto r = FrameRenderer::create(s, o);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
    if (!r.ok()) return {};
    auto f = (*r)->render(0, camera);
    EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message());
    return f.ok() ? std::move(*f) : FrameResult{};
}

// The pixel a view-space point (camera at the origin looking down −Z) falls in.
glm::ivec2 pixelOf(const glm::vec3& p) {
    const float t = std::tan(kYfov * 0.5f), aspect = static_cast<float>(kW) / static_cast<float>(kH);
    const float nx = (p.x / -p.z) / (t * aspect), ny = (p.y / -p.z) / t;
    return {static_cast<int>(std::floor((nx * 0.5f + 0.5f) * kW)), static_cast<int>(std::floor((0.5f - ny * 0.5f) * kH))};
}

glm::vec3 hdrAt(const FrameResult& f, glm::ivec2 p) {
    const size_t i = (static_cast<size_t>(p.y) * kW + static_cast<size_t>(p.x)) * 4;
    return {f.images.hdr[i], f.images.hdr[i + 1], f.images.hdr[i + 2]};
}

float channelAt(const FrameResult& f, const std::string& name, glm::ivec2 p) {
    for (const auto& c : f.images.gbuffer)
        if (c.name == name) return c.data[static_cast<size_t>(p.y) * kW + static_cast<size_t>(p.x)];
    ADD_FAILURE() << "no channel " << name;
    return 0.0f;
}

// A quad of half size 0.6 at view-space centre `c`: whether pixel (x, y) lies within `margin`
// pixels of its screen rectangle (inside when margin < 0: that far inside its edges).
bool nearQuad(const glm::vec3& c, int x, int y, int margin) {
    const glm::ivec2 a = pixelOf(c + glm::vec3(-0.6f, 0.6f, 0)), b = pixelOf(c + glm::vec3(0.6f, -0.6f, 0));
    return x >= a.x - margin && x <= b.x + margin && y >= a.y - margin && y <= b.y + margin;
}

std::string writeGltf(const Scene& s, const std::string& name) {
    const std::string path = (std::filesystem::temp_directory_path() / name).string();
    EXPECT_TRUE(exportGltf(s, path).ok());
    return path;
}

}  // namespace

// The glTF path: alphaMode BLEND reaches Material::blend (not a mask), and the objects are drawn
// blended over the wall, back to front whatever the file's order.
TEST(Transparent, GltfBlendMaterialsAreBlendedBackToFrontWhateverTheFileOrder) {
    const Scene original = blendScene(false);
    const std::string pathA = writeGltf(blendScene(false), "cellframe_forward_a.gltf");
    const std::string pathB = writeGltf(blendScene(true), "cellframe_forward_b.gltf");
    {
        std::ifstream in(pathA);
        std::stringstream text;
        text << in.rdbuf();
        EXPECT_NE(text.str().find("\"BLEND\""), std::string::npos) << "the file holds alphaMode BLEND";
    }
    auto a = loadGltf(pathA);
    auto b = loadGltf(pathB);
    ASSERT_TRUE(a.ok()) << a.error().message();
    ASSERT_TRUE(b.ok()) << b.error().message();
    size_t blended = 0;
    for (const Material& m : a->materials) {
        blended += m.blend;
        EXPECT_FALSE(m.alphaMask) << m.name;
    }
    EXPECT_EQ(blended, 2u);
    for (size_t i = 0; i < a->objects.size(); ++i)
        if (a->transparent(i)) {
            EXPECT_FALSE(a->objects[i].castsShadows) << "a transparent object casts no shadow";
        }

    const Camera& cam = original.cameras[0];
    const FrameResult fa = render(*a, options(), cam);
    const FrameResult fb = render(*b, options(), cam);
    ASSERT_FALSE(fa.images.hdr.empty());
    ASSERT_FALSE(fb.images.hdr.empty());
    EXPECT_EQ(fa.stats.transparent.objects, 2u);
    EXPECT_EQ(fa.stats.transparent.uberLights, 0u);  // no lights, no sun
    EXPECT_EQ(fa.stats.objectsVisible, 1u) << "the G-buffer holds the wall only";

    // Over: c' = α · C + (1 − α) · c, the red quad (further) first, then the blue one.
    const glm::vec3 wall(1.0f), red(2.0f, 0, 0), blue(0, 0, 2.0f);
    const float alpha = 0.5f;
    const glm::vec3 overRed = alpha * red + (1 - alpha) * wall;
    const glm::vec3 overBlue = alpha * blue + (1 - alpha) * wall;
    const glm::vec3 both = alpha * blue + (1 - alpha) * overRed;
    const glm::vec3 wrongOrder = alpha * red + (1 - alpha) * overBlue;
    ASSERT_GT(glm::length(both - wrongOrder), 0.4f);  // the test tells the orders apart
    struct Probe {
        glm::ivec2 pixel;
        glm::vec3 expected;
        const char* what;
    };
    const Probe probes[] = {{pixelOf({-0.7f, 0, -3}), overRed, "red only"},
                            {pixelOf({0.8f, 0, -2}), overBlue, "blue only"},
                            {pixelOf({0.0f, 0.1f, -2}), both, "both"},
                            {pixelOf({-3.0f, 0, -5}), wall, "wall"}};
    // Each object's cover and light each round RT0 to 8 bits: 3 steps hold two objects.
    for (const Probe& p : probes) {
        const glm::vec3 got = hdrAt(fa, p.pixel);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(got[c], p.expected[c], 3 * kStep) << p.what << " channel " << c << " at " << p.pixel.x << "," << p.pixel.y;
    }
    // RT0's a stays the luminance of its rgb where the quads blend (both channels blended alike).
    const glm::ivec2 centre = probes[2].pixel;
    const float lum = 0.2126f * channelAt(fa, "accum.R", centre) + 0.7152f * channelAt(fa, "accum.G", centre) +
                      0.0722f * channelAt(fa, "accum.B", centre);
    EXPECT_NEAR(channelAt(fa, "accum.intensity", centre), lum, 3 * kStep);
    // The sort decides, not the file: the swapped file renders the same image, bit for bit.
    EXPECT_EQ(fa.images.hdr, fb.images.hdr);
    EXPECT_EQ(fa.stats.imageHash, fb.stats.imageHash);
    std::filesystem::remove(pathA);
    std::filesystem::remove(pathB);
}

// --no-transparent: the transparent objects are not drawn; every pixel away from them is
// unchanged, every pixel well inside them changes.
TEST(Transparent, SwitchingThePassOffChangesOnlyTheTransparentPixels) {
    const Scene s = blendScene(false);
    RenderOptions off = options();
    off.transparent = false;
    const FrameResult on = render(s, options(), s.cameras[0]);
    const FrameResult without = render(s, off, s.cameras[0]);
    ASSERT_FALSE(on.images.hdr.empty());
    ASSERT_FALSE(without.images.hdr.empty());
    EXPECT_EQ(without.stats.transparent.objects, 0u);
    for (const PassStats& p : without.stats.passes) EXPECT_NE(p.name, "transparent");
    const glm::vec3 red(-0.3f, 0, -3), blue(0.3f, 0, -2);
    size_t inside = 0, outside = 0;
    for (int y = 0; y < static_cast<int>(kH); ++y)
        for (int x = 0; x < static_cast<int>(kW); ++x) {
            const glm::vec3 a = hdrAt(on, {x, y}), b = hdrAt(without, {x, y});
            if (!nearQuad(red, x, y, 1) && !nearQuad(blue, x, y, 1)) {
                ++outside;
                EXPECT_EQ(a, b) << "outside the transparent objects at " << x << "," << y;
            } else if (nearQuad(red, x, y, -1) || nearQuad(blue, x, y, -1)) {
                ++inside;
                EXPECT_GT(glm::length(a - b), 0.2f) << "inside a transparent object at " << x << "," << y;
            }
        }
    EXPECT_GT(inside, 500u);
    EXPECT_GT(outside, 5000u);
    // Off, their pixels are the wall's.
    const glm::vec3 atCentre = hdrAt(without, pixelOf({0, 0.1f, -2}));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(atCentre[c], 1.0f, kStep);
}

// The uber-lights: the most influential lights at the object's bounds (radiance with the lights'
// falloff), the sun among them by its radiance, at most four, lights out of range never.
TEST(Transparent, UberLightsAreTheMostInfluentialInRange) {
    Scene s;
    s.sun.intensity = 2.0f;
    s.sun.color = glm::vec3(1.0f);
    const float intensity[] = {1.0f, 8.0f, 3.0f, 20.0f, 5.0f, 4.0f};
    const float distance[] = {1.0f, 1.0f, 1.0f, 30.0f, 2.0f, 0.5f};
    for (int i = 0; i < 6; ++i) {
        Light l;
        l.position = glm::vec3(distance[i] + 1.0f, 0, 0);  // the bounds end at x = 1
        l.intensity = intensity[i];
        l.range = 10.0f;
        s.lights.push_back(l);
    }
    RenderOptions opt;
    const FrameResources res;
    const PassContext ctx{s, opt, res};
    Bounds b;
    b.extend(glm::vec3(-1.0f)), b.extend(glm::vec3(1.0f));
    SunPlan sun;
    sun.enabled = true;
    sun.radiance = glm::vec3(2.0f);
    const std::vector<UberLight> chosen = chooseUberLights(ctx, b, sun);
    ASSERT_EQ(chosen.size(), 4u);
    // Scores: intensity · (1 − d²/100)²: light 1 7.84, light 4 4.61, light 5 3.95, light 2 2.94,
    // the sun 2, light 0 0.98; light 3 is out of range.
    EXPECT_EQ(chosen[0].index, 1u);
    EXPECT_EQ(chosen[1].index, 4u);
    EXPECT_EQ(chosen[2].index, 5u);
    EXPECT_EQ(chosen[3].index, 2u);
    for (size_t i = 1; i < chosen.size(); ++i) EXPECT_GE(chosen[i - 1].score, chosen[i].score);
    // A spot aimed away from the object is left out, one aimed at it is scored like a point light.
    Light away;
    away.type = LightType::kSpot;
    away.position = glm::vec3(2.5f, 0, 0);  // outside the bounds' sphere (radius √3)
    away.direction = glm::vec3(1, 0, 0);
    away.intensity = 50.0f;
    away.range = 10.0f;
    away.outerCone = 0.5f;
    s.lights.push_back(away);
    EXPECT_EQ(chooseUberLights(ctx, b, sun)[0].index, 1u) << "the spot aimed away takes no slot";
    s.lights.back().direction = glm::vec3(-1, 0, 0);
    EXPECT_EQ(chooseUberLights(ctx, b, sun)[0].index, 6u) << "the spot aimed at the object is the strongest";
    s.lights.pop_back();
    // Brighter sun: it takes a slot; lights off: the sun alone.
    sun.radiance = glm::vec3(5.0f);
    const std::vector<UberLight> withSun = chooseUberLights(ctx, b, sun);
    ASSERT_EQ(withSun.size(), 4u);
    EXPECT_EQ(withSun[1].index, UberLight::kSun);
    opt.lights = false;
    const std::vector<UberLight> sunOnly = chooseUberLights(ctx, b, sun);
    ASSERT_EQ(sunOnly.size(), 1u);
    EXPECT_EQ(sunOnly[0].index, UberLight::kSun);
}

// The street's shop windows: drawn by the pass, the frame bit-identical for any SPU count and
// allocator (the job's order is the slot's; the sort is its own).
TEST(Transparent, StreetGlassIsBitIdenticalAcrossSpusAndAllocators) {
    const Scene& street = cf::render::testing::reducedStreet();
    size_t panes = 0;
    for (size_t i = 0; i < street.objects.size(); ++i) panes += street.transparent(i);
    EXPECT_GT(panes, 4u) << "builtin:street has shop windows";
    RenderOptions base = cf::render::testing::smallFrame();
    base.spus = 1;
    const FrameResult ref = render(street, base, street.cameras[0]);
    ASSERT_FALSE(ref.images.ldr.empty());
    EXPECT_GT(ref.stats.transparent.objects, 0u) << "the default camera sees some glass";
    EXPECT_GE(ref.stats.transparent.uberLights, ref.stats.transparent.objects);  // the sun at least
    EXPECT_LE(ref.stats.transparent.uberLights, 4 * ref.stats.transparent.objects);
    RenderOptions off = base;
    off.transparent = false;
    EXPECT_NE(render(street, off, street.cameras[0]).stats.imageHash, ref.stats.imageHash) << "the glass shows";
    for (int spus : {6, 3}) {
        for (auto kind : {cf::alloc::StrategyKind::kFencedBlocks, cf::alloc::StrategyKind::kRing, cf::alloc::StrategyKind::kDoubleBuffer}) {
            RenderOptions o = base;
            o.spus = spus;
            o.allocator = kind;
            const FrameResult f = render(street, o, street.cameras[0]);
            EXPECT_EQ(f.stats.imageHash, ref.stats.imageHash) << spus << " SPUs, allocator " << cf::alloc::strategyName(kind);
            EXPECT_EQ(f.images.hdr, ref.images.hdr);
            EXPECT_EQ(f.stats.transparent.objects, ref.stats.transparent.objects);
        }
    }
}

// The golden image: the two quads over the wall, lit by a point light, a spot and the sun (their
// diffuse and highlights), at 160 × 96.
TEST(Transparent, GoldenImage) {
    Scene s = blendScene(false);
    s.ambient = glm::vec3(0.05f);
    s.materials[0].albedo = glm::vec3(0.25f);
    s.materials[0].emissive = glm::vec3(0.0f);
    for (int m : {1, 2}) {
        s.materials[static_cast<size_t>(m)].albedo = m == 1 ? glm::vec3(0.9f, 0.3f, 0.2f) : glm::vec3(0.2f, 0.4f, 0.9f);
        s.materials[static_cast<size_t>(m)].emissive = glm::vec3(0.0f);
        s.materials[static_cast<size_t>(m)].specPower = 128.0f;
        s.materials[static_cast<size_t>(m)].specIntensity = 0.8f;
        s.materials[static_cast<size_t>(m)].alpha = 0.4f;
    }
    s.sun.intensity = 0.5f;
    s.sun.direction = glm::normalize(glm::vec3(-0.3f, 0.4f, 1.0f));
    Light point;
    point.position = glm::vec3(0.6f, 0.4f, -1.2f);
    point.color = glm::vec3(1.0f, 0.8f, 0.5f);
    point.intensity = 1.0f;
    point.range = 6.0f;
    Light spot;
    spot.type = LightType::kSpot;
    spot.position = glm::vec3(-1.5f, 1.5f, -1.0f);
    spot.direction = glm::normalize(glm::vec3(0.5f, -0.5f, -1.0f));
    spot.color = glm::vec3(0.5f, 0.7f, 1.0f);
    spot.intensity = 1.5f;
    spot.range = 8.0f;
    s.lights = {point, spot};
    // The transparent pass alone among the effects (the golden shows it, not the post chain's).
    RenderOptions o = cf::render::testing::withoutEffects(options());
    o.transparent = true;
    o.sun = true;
    const FrameResult f = render(s, o, s.cameras[0]);
    ASSERT_FALSE(f.images.ldr.empty());
    EXPECT_EQ(f.stats.transparent.objects, 2u);
    EXPECT_EQ(f.stats.transparent.uberLights, 6u);  // each quad: the point light, the spot and the sun
    cf::test::Rgba8Image img{kW, kH, f.images.ldr};
    const std::string why = cf::test::checkGolden("transparent", img, 2);
    EXPECT_TRUE(why.empty()) << why;
}
