// The bake on a hand-built scene with known answers: a wall between the sun and part of the
// ground, a slab overhanging another part, dynamic objects in the open and in the shadow.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "renderer/bake.h"
#include "renderer/street.h"

namespace cf::render {
namespace {

constexpr float kPi = 3.14159265f;
constexpr int kGroundCells = 40;  // 20 m × 20 m at 0.5 m
constexpr float kGroundHalf = 10.0f;

Mesh groundMesh() {
    Mesh m;
    m.name = "ground";
    for (int j = 0; j <= kGroundCells; ++j)
        for (int i = 0; i <= kGroundCells; ++i) {
            const float x = -kGroundHalf + 0.5f * static_cast<float>(i), z = -kGroundHalf + 0.5f * static_cast<float>(j);
            m.positions.emplace_back(x, 0.0f, z);
            m.normals.emplace_back(0.0f, 1.0f, 0.0f);
        }
    const uint32_t row = kGroundCells + 1;
    for (uint32_t j = 0; j < kGroundCells; ++j)
        for (uint32_t i = 0; i < kGroundCells; ++i) {
            const uint32_t a = j * row + i;
            m.indices.insert(m.indices.end(), {a, a + row, a + row + 1, a, a + row + 1, a + 1});
        }
    m.computeBounds();
    return m;
}

// An axis-aligned box with flat faces (4 vertices each).
Mesh boxMesh(const glm::vec3& lo, const glm::vec3& hi) {
    Mesh m;
    m.name = "box";
    const glm::vec3 c[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                            {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
    const int faces[6][4] = {{1, 2, 6, 5}, {0, 4, 7, 3}, {3, 7, 6, 2}, {0, 1, 5, 4}, {4, 5, 6, 7}, {0, 3, 2, 1}};
    const glm::vec3 normals[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int f = 0; f < 6; ++f) {
        const uint32_t first = static_cast<uint32_t>(m.positions.size());
        for (int k = 0; k < 4; ++k) m.positions.push_back(c[faces[f][k]]), m.normals.push_back(normals[f]);
        m.indices.insert(m.indices.end(), {first, first + 1, first + 2, first, first + 2, first + 3});
    }
    m.computeBounds();
    return m;
}

// Sun at 45° towards +z. The wall (z ∈ [2, 2.5], 3 m high) shadows the ground for z ∈ [−1, 2],
// |x| < 3; the slab at 2 m covers x, z ∈ [−8, −5].
Scene testScene() {
    Scene s;
    s.source = "test";
    s.materials.push_back(Material{});
    s.sun.direction = glm::normalize(glm::vec3(0.0f, 1.0f, 1.0f));
    s.skyColor = {0.4f, 0.5f, 0.6f};
    s.groundColor = {0.1f, 0.08f, 0.06f};
    s.meshes.push_back(groundMesh());
    s.meshes.push_back(boxMesh({-3.0f, 0.0f, 2.0f}, {3.0f, 3.0f, 2.5f}));
    s.meshes.push_back(boxMesh({-8.0f, 2.0f, -8.0f}, {-5.0f, 2.2f, -5.0f}));
    s.meshes.push_back(boxMesh({-0.2f, -0.2f, -0.2f}, {0.2f, 0.2f, 0.2f}));
    for (int m = 0; m < 3; ++m) {
        Object o;
        o.name = s.meshes[static_cast<size_t>(m)].name;
        o.mesh = m;
        s.objects.push_back(o);
    }
    Object open;
    open.name = "drone_open";
    open.mesh = 3;
    open.dynamic = true;
    open.motion.spin = 1.0f;
    open.world[3] = glm::vec4(8.0f, 2.5f, 8.0f, 1.0f);
    s.objects.push_back(open);
    Object shaded = open;
    shaded.name = "drone_shaded";
    shaded.world[3] = glm::vec4(0.0f, 0.5f, 0.5f, 1.0f);
    s.objects.push_back(shaded);
    return s;
}

BakeOptions testOptions() {
    BakeOptions o;
    o.sunMapSize = 512;
    o.skyMapSize = 256;
    o.skyDirections = 64;
    o.probeSpacing = 1.0f;
    return o;
}

// The baked value of the ground vertex nearest to (x, z).
glm::vec4 groundAt(const Scene& s, float x, float z) {
    const int i = static_cast<int>(std::lround((x + kGroundHalf) / 0.5f)), j = static_cast<int>(std::lround((z + kGroundHalf) / 0.5f));
    return s.objects[0].bakedVertexLight.at(static_cast<size_t>(j * (kGroundCells + 1) + i));
}

bool sameBits(const Scene& a, const Scene& b) {
    if (a.objects.size() != b.objects.size() || a.probes.sh.size() != b.probes.sh.size() || a.probes.dims != b.probes.dims) return false;
    for (size_t i = 0; i < a.objects.size(); ++i) {
        const Object &x = a.objects[i], &y = b.objects[i];
        if (x.bakedVertexLight.size() != y.bakedVertexLight.size()) return false;
        if (!x.bakedVertexLight.empty() &&
            std::memcmp(x.bakedVertexLight.data(), y.bakedVertexLight.data(), x.bakedVertexLight.size() * sizeof(glm::vec4)) != 0)
            return false;
        if (std::memcmp(x.sh.data(), y.sh.data(), sizeof(SH9)) != 0 || x.sunVisibility != y.sunVisibility) return false;
    }
    return std::memcmp(a.probes.sh.data(), b.probes.sh.data(), a.probes.sh.size() * sizeof(SH9)) == 0 &&
           a.probes.sunVisibility == b.probes.sunVisibility;
}

class BakeTest : public ::testing::Test {
protected:
    void SetUp() override {
        scene = testScene();
        stats = bake(scene, testOptions());
    }
    Scene scene;
    BakeStats stats;
};

TEST_F(BakeTest, ReportsWhatItBaked) {
    EXPECT_EQ(stats.staticObjects, 3u);
    EXPECT_EQ(stats.dynamicObjects, 2u);
    EXPECT_EQ(stats.verticesBaked, static_cast<size_t>((kGroundCells + 1) * (kGroundCells + 1) + 2 * 24));
    EXPECT_EQ(stats.probes, scene.probes.sh.size());
    EXPECT_GT(stats.probes, 100u);
    EXPECT_FALSE(stats.cacheHit);
    for (const Object& o : scene.objects)
        EXPECT_EQ(o.bakedVertexLight.size(), o.dynamic ? 0u : scene.meshes[static_cast<size_t>(o.mesh)].positions.size()) << o.name;
}

TEST_F(BakeTest, WallShadowsTheGround) {
    EXPECT_LT(groundAt(scene, 0.0f, 0.5f).a, 0.05f);
    EXPECT_LT(groundAt(scene, -2.0f, 1.5f).a, 0.05f);
    EXPECT_LT(groundAt(scene, 2.0f, -0.5f).a, 0.05f);
    EXPECT_GT(groundAt(scene, 7.0f, 0.0f).a, 0.95f);   // beside the wall
    EXPECT_GT(groundAt(scene, 0.0f, -3.0f).a, 0.95f);  // beyond the shadow's tip
    EXPECT_GT(groundAt(scene, 0.0f, 6.0f).a, 0.95f);   // on the sun's side
    // The wall's faces: the one towards the sun is lit, the back one faces away.
    const Object& wall = scene.objects[1];
    const Mesh& m = scene.meshes[1];
    for (size_t v = 0; v < m.positions.size(); ++v) {
        if (m.normals[v].z > 0.5f) {
            EXPECT_GT(wall.bakedVertexLight[v].a, 0.95f);
        } else if (m.normals[v].z < -0.5f) {
            EXPECT_EQ(wall.bakedVertexLight[v].a, 0.0f);
        }
    }
}

TEST_F(BakeTest, OverhangBlocksTheSky) {
    const glm::vec3 open(groundAt(scene, 6.5f, -6.5f)), covered(groundAt(scene, -6.5f, -6.5f));
    EXPECT_LT(covered.b, 0.7f * open.b);
    // The slab's view factor from the point below its centre: four 1.5 m × 1.5 m quadrants 2 m up,
    // each F = 1/(2π) · 2 · A/√(1+A²) · atan(A/√(1+A²)) with A = 0.75. The covered point sees the
    // bounce over that fraction and the sky over the rest.
    const float a = 0.75f, r = std::sqrt(1.0f + a * a);
    const float blocked = 4.0f * (2.0f * a / r * std::atan(a / r)) / (2.0f * kPi);
    EXPECT_NEAR(blocked, 0.413f, 0.001f);
    const float expected = kPi * (scene.skyColor.b * (1.0f - blocked) + scene.groundColor.b * blocked);
    EXPECT_NEAR(covered.b, expected, 0.12f * expected);
    // Open ground sees (nearly) the whole sky: E = π · sky for an unoccluded horizontal surface.
    EXPECT_GT(open.b, 0.85f * kPi * scene.skyColor.b);
    EXPECT_LT(open.b, 1.03f * kPi * scene.skyColor.b);
    // Under the slab most of the hemisphere is the bounce.
    EXPECT_GT(covered.b, kPi * scene.groundColor.b * 0.9f);
}

TEST_F(BakeTest, ProbesSeeTheSkyAbove) {
    // The top corner probe away from the wall: upward irradiance is π · sky, downward π · ground.
    const glm::vec3 corner(scene.probes.bounds.max.x, scene.probes.bounds.max.y, scene.probes.bounds.max.z);
    const SH9 sh = scene.probes.sample(corner);
    const glm::vec3 up = shIrradiance(sh, {0, 1, 0}) / kPi, down = shIrradiance(sh, {0, -1, 0}) / kPi;
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(up[c], scene.skyColor[c], 0.05f * scene.skyColor[c]);
        EXPECT_NEAR(down[c], scene.groundColor[c], 0.05f);
    }
    // Under the slab the probe sees less sky.
    const SH9 under = scene.probes.sample({-6.5f, 1.0f, -6.5f});
    EXPECT_LT(shIrradiance(under, {0, 1, 0}).b, 0.6f * shIrradiance(sh, {0, 1, 0}).b);
}

TEST_F(BakeTest, DynamicObjectsSampleTheProbes) {
    const Object& open = scene.objects[3];
    const Object& shaded = scene.objects[4];
    EXPECT_TRUE(open.bakedVertexLight.empty());
    EXPECT_GT(open.sunVisibility, 0.95f);
    EXPECT_LT(shaded.sunVisibility, 0.05f);
    EXPECT_GT(shIrradiance(open.sh, {0, 1, 0}).b, 0.8f * kPi * scene.skyColor.b);
    float expected = 0.0f;
    const SH9 direct = scene.probes.sample({8.0f, 2.5f, 8.0f}, &expected);
    EXPECT_EQ(std::memcmp(direct.data(), open.sh.data(), sizeof(SH9)), 0);
    EXPECT_EQ(expected, open.sunVisibility);
}

TEST_F(BakeTest, SameBitsOnOneAndTwoThreads) {
    Scene one = testScene(), two = testScene();
    BakeOptions o = testOptions();
    o.threads = 1;
    bake(one, o);
    o.threads = 2;
    bake(two, o);
    EXPECT_TRUE(sameBits(one, two));
    EXPECT_TRUE(sameBits(one, scene));
}

TEST(BakeKey, FollowsTheInputs) {
    const Scene a = testScene();
    Scene b = testScene();
    EXPECT_EQ(bakeKey(a), bakeKey(b));
    b.sun.direction = glm::normalize(glm::vec3(0.1f, 1.0f, 1.0f));
    EXPECT_NE(bakeKey(a), bakeKey(b));
    Scene c = testScene();
    c.meshes[1].positions[0].y += 0.01f;
    EXPECT_NE(bakeKey(a), bakeKey(c));
    Scene d = testScene();
    d.objects[1].world[3].x += 0.5f;
    EXPECT_NE(bakeKey(a), bakeKey(d));
    Scene e = testScene();
    e.skyColor.r += 0.01f;
    EXPECT_NE(bakeKey(a), bakeKey(e));
    BakeOptions o;
    o.skyDirections = 32;
    EXPECT_NE(bakeKey(a), bakeKey(a, o));
    o = {};
    o.threads = 1;
    o.cacheDir = "/elsewhere";
    EXPECT_EQ(bakeKey(a), bakeKey(a, o)) << "threads and the cache's place do not change the result";
}

class BakeCacheTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir = std::filesystem::temp_directory_path() /
              ("cellframe-bake-test-" + std::to_string(::getpid()) + "-" +
               ::testing::UnitTest::GetInstance()->current_test_info()->name());
        std::filesystem::remove_all(dir);
        options = testOptions();
        options.cacheDir = dir.string();
    }
    void TearDown() override { std::filesystem::remove_all(dir); }
    std::filesystem::path dir;
    BakeOptions options;
};

TEST_F(BakeCacheTest, SecondRunHits) {
    Scene first = testScene();
    const BakeStats s1 = bake(first, options);
    EXPECT_FALSE(s1.cacheHit);
    EXPECT_TRUE(s1.cacheWritten);
    EXPECT_TRUE(std::filesystem::exists(s1.cacheFile));
    EXPECT_EQ(std::filesystem::path(s1.cacheFile).parent_path(), dir);

    Scene second = testScene();
    const BakeStats s2 = bake(second, options);
    EXPECT_TRUE(s2.cacheHit);
    EXPECT_FALSE(s2.cacheWritten);
    EXPECT_EQ(s2.key, s1.key);
    EXPECT_EQ(s2.verticesBaked, s1.verticesBaked);
    EXPECT_TRUE(sameBits(first, second));
    // No temporary files are left behind.
    int files = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        EXPECT_EQ(entry.path().extension(), ".bin");
        ++files;
    }
    EXPECT_EQ(files, 1);

    // A different scene has a different key: a miss, and a second file.
    Scene moved = testScene();
    moved.objects[1].world[3].z -= 1.0f;
    const BakeStats s3 = bake(moved, options);
    EXPECT_FALSE(s3.cacheHit);
    EXPECT_NE(s3.cacheFile, s1.cacheFile);
}

TEST_F(BakeCacheTest, CorruptOrShortFilesAreIgnored) {
    Scene fresh = testScene();
    const BakeStats s1 = bake(fresh, options);
    ASSERT_TRUE(s1.cacheWritten);
    const auto size = std::filesystem::file_size(s1.cacheFile);

    // One flipped bit in the payload.
    {
        std::fstream f(s1.cacheFile, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(static_cast<std::streamoff>(size / 2));
        char byte = 0;
        f.read(&byte, 1);
        byte = static_cast<char>(byte ^ 0x10);
        f.seekp(static_cast<std::streamoff>(size / 2));
        f.write(&byte, 1);
    }
    Scene afterCorruption = testScene();
    const BakeStats s2 = bake(afterCorruption, options);
    EXPECT_FALSE(s2.cacheHit);
    EXPECT_TRUE(s2.cacheWritten) << "the bad file is replaced";
    EXPECT_TRUE(sameBits(fresh, afterCorruption));

    // Truncated.
    std::filesystem::resize_file(s1.cacheFile, size - 7);
    Scene afterTruncation = testScene();
    EXPECT_FALSE(bake(afterTruncation, options).cacheHit);
    EXPECT_TRUE(sameBits(fresh, afterTruncation));

    // A valid file for another key, renamed into this key's place.
    Scene other = testScene();
    other.skyColor = {1.0f, 0.0f, 0.0f};
    const BakeStats so = bake(other, options);
    std::filesystem::rename(so.cacheFile, s1.cacheFile);
    Scene afterSwap = testScene();
    EXPECT_FALSE(bake(afterSwap, options).cacheHit);
    EXPECT_TRUE(sameBits(fresh, afterSwap));

    // And after all that, the rewritten file hits again.
    Scene last = testScene();
    EXPECT_TRUE(bake(last, options).cacheHit);
    EXPECT_TRUE(sameBits(fresh, last));
}

TEST(BakeStreet, QuickStreetHasSunAndShade) {
    Scene s = buildStreet({.detail = 0.25f});
    BakeOptions o;
    o.sunMapSize = 1024;
    o.skyMapSize = 256;
    o.skyDirections = 24;
    const BakeStats stats = bake(s, o);
    EXPECT_GT(stats.verticesBaked, 10'000u);
    size_t lit = 0, shaded = 0, upward = 0;
    float minSky = 1e9f, maxSky = 0.0f;
    for (const Object& obj : s.objects) {
        if (obj.dynamic) {
            EXPECT_GT(glm::length(shIrradiance(obj.sh, {0, 1, 0})), 0.0f) << obj.name;
            continue;
        }
        const Mesh& m = s.meshes[static_cast<size_t>(obj.mesh)];
        ASSERT_EQ(obj.bakedVertexLight.size(), m.positions.size());
        for (size_t v = 0; v < m.positions.size(); ++v) {
            const glm::vec4& b = obj.bakedVertexLight[v];
            ASSERT_TRUE(std::isfinite(b.r) && std::isfinite(b.a));
            ASSERT_GE(b.a, 0.0f);
            ASSERT_LE(b.a, 1.0f);
            if (m.normals[v].y > 0.9f && m.name.rfind("asphalt", 0) == 0) {
                ++upward;
                lit += b.a > 0.9f, shaded += b.a < 0.1f;
                minSky = std::min(minSky, b.b), maxSky = std::max(maxSky, b.b);
            }
        }
    }
    // The facades throw long shadows across the road, but not over all of it.
    EXPECT_GT(lit, upward / 10);
    EXPECT_GT(shaded, upward / 10);
    EXPECT_LT(minSky, 0.8f * maxSky) << "the road near the facades sees less sky than its middle";
}

// A sun-baked object (distant geometry, Object::sunBaked): the bake adds the sun's diffuse light at
// its baked visibility to the vertex light (π · radiance · N·L · visibility as irradiance, so that
// RT0's albedo · E / π equals the real-time sun's diffuse term) and leaves it no sun occlusion, so the real-time sun's
// mask skips it. The same scene without the flag is the control: identical otherwise.
TEST(Bake, SunBakedObjectsCarryTheSunInTheirLightMap) {
    Scene plain = testScene(), baked = testScene();
    baked.objects[0].sunBaked = true;  // the ground
    bake(plain, testOptions());
    bake(baked, testOptions());
    const std::vector<glm::vec4>& p = plain.objects[0].bakedVertexLight;
    const std::vector<glm::vec4>& b = baked.objects[0].bakedVertexLight;
    ASSERT_EQ(p.size(), b.size());
    const glm::vec3 radiance = plain.sun.color * plain.sun.intensity * 3.14159265f;  // as irradiance: RT0 divides by π
    const float ndotl = glm::dot(glm::vec3(0, 1, 0), plain.sun.direction);  // the ground faces up
    size_t lit = 0, shadowed = 0;
    for (size_t v = 0; v < p.size(); ++v) {
        EXPECT_EQ(b[v].w, 0.0f) << "vertex " << v;
        const glm::vec3 expect = glm::vec3(p[v]) + radiance * (p[v].w * ndotl);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(b[v][c], expect[c], 1e-5f) << "vertex " << v;
        lit += p[v].w > 0.99f, shadowed += p[v].w < 0.01f;
    }
    EXPECT_GT(lit, 0u);
    EXPECT_GT(shadowed, 0u) << "the wall's shadow is baked into the sun-baked ground";
    // The other objects are untouched.
    EXPECT_EQ(plain.objects[1].bakedVertexLight, baked.objects[1].bakedVertexLight);
    EXPECT_NE(bakeKey(plain, testOptions()), bakeKey(baked, testOptions()));
}

}  // namespace
}  // namespace cf::render
