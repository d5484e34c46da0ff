// The built-in level: deterministic, within its triangle budget, well formed, with its light rig,
// cameras and moving objects.
#include <algorithm>
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "renderer/street.h"

namespace cf::render {
namespace {

// FNV-1a over the bits of everything the generator produces.
class Fnv {
public:
    void bytes(const void* p, size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        for (size_t i = 0; i < n; ++i) m_h = (m_h ^ b[i]) * 0x100000001B3ull;
    }
    template <typename T>
    void vec(const std::vector<T>& v) {
        if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
    }
    uint64_t value() const { return m_h; }

private:
    uint64_t m_h = 0xCBF29CE484222325ull;
};

uint64_t sceneHash(const Scene& s) {
    Fnv h;
    for (const Mesh& m : s.meshes) h.vec(m.positions), h.vec(m.normals), h.vec(m.uvs), h.vec(m.tangents), h.vec(m.indices);
    for (const Texture& t : s.textures) h.vec(t.texels);
    for (const Object& o : s.objects) h.bytes(&o.world, sizeof o.world), h.bytes(&o.mesh, sizeof o.mesh);
    for (const Light& l : s.lights) h.bytes(&l.position, sizeof l.position), h.bytes(&l.direction, sizeof l.direction);
    return h.value();
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

class StreetTest : public ::testing::Test {
protected:
    static void SetUpTestSuite() { s_scene = new Scene(buildStreet()); }
    static void TearDownTestSuite() { delete s_scene, s_scene = nullptr; }
    static const Scene& scene() { return *s_scene; }

private:
    static inline Scene* s_scene = nullptr;
};

TEST_F(StreetTest, IsDeterministic) {
    const Scene again = buildStreet();
    EXPECT_EQ(sceneHash(scene()), sceneHash(again));
    EXPECT_EQ(scene().triangleCount(), again.triangleCount());
    StreetOptions other;
    other.seed ^= 1;
    EXPECT_NE(sceneHash(scene()), sceneHash(buildStreet(other))) << "the seed must change the level";
}

TEST_F(StreetTest, TriangleBudgetAndMeshSizes) {
    EXPECT_EQ(scene().source, "builtin:street");
    const size_t triangles = scene().triangleCount();
    EXPECT_GE(triangles, 200'000u);
    EXPECT_LE(triangles, 300'000u);
    EXPECT_LT(scene().meshes.size(), 400u);
    for (const Mesh& m : scene().meshes) {
        EXPECT_GT(m.triangleCount(), 0u) << m.name;
        EXPECT_LE(m.triangleCount(), 25'000u) << m.name;
    }
    // Props are instanced: some meshes are drawn by several objects.
    std::vector<int> uses(scene().meshes.size(), 0);
    for (const Object& o : scene().objects) ++uses[static_cast<size_t>(o.mesh)];
    EXPECT_GE(*std::max_element(uses.begin(), uses.end()), 10);
}

TEST_F(StreetTest, DetailScalesTriangles) {
    const Scene quick = buildStreet({.detail = 0.25f});
    EXPECT_LT(quick.triangleCount(), scene().triangleCount() / 2);
    EXPECT_GT(quick.triangleCount(), 10'000u);
    EXPECT_EQ(quick.lights.size(), scene().lights.size()) << "the rig does not depend on the detail";
}

TEST_F(StreetTest, MeshesAreWellFormed) {
    const Scene& s = scene();
    for (const Mesh& m : s.meshes) {
        SCOPED_TRACE(m.name);
        const size_t n = m.positions.size();
        ASSERT_EQ(m.normals.size(), n);
        ASSERT_EQ(m.uvs.size(), n);
        ASSERT_EQ(m.tangents.size(), n);
        ASSERT_EQ(m.indices.size() % 3, 0u);
        ASSERT_GE(m.material, 0);
        ASSERT_LT(static_cast<size_t>(m.material), s.materials.size());
        for (uint32_t i : m.indices) ASSERT_LT(i, n);
        for (size_t v = 0; v < n; ++v) {
            ASSERT_TRUE(finite(m.positions[v]));
            ASSERT_NEAR(glm::length(m.normals[v]), 1.0f, 1e-3f);
            ASSERT_NEAR(glm::length(glm::vec3(m.tangents[v])), 1.0f, 1e-3f);
            ASSERT_NEAR(std::abs(glm::dot(glm::vec3(m.tangents[v]), m.normals[v])), 0.0f, 1e-3f);
            ASSERT_EQ(std::abs(m.tangents[v].w), 1.0f);
            ASSERT_TRUE(std::isfinite(m.uvs[v].x) && std::isfinite(m.uvs[v].y));
        }
        for (size_t v = 0; v < n; ++v) {
            ASSERT_LE(m.bounds.min.x, m.positions[v].x);
            ASSERT_GE(m.bounds.max.y, m.positions[v].y);
        }
        // Winding agrees with the normals: front faces are counter-clockwise.
        size_t agree = 0, total = 0;
        for (size_t t = 0; t < m.indices.size(); t += 3) {
            const glm::vec3 &a = m.positions[m.indices[t]], &b = m.positions[m.indices[t + 1]], &c = m.positions[m.indices[t + 2]];
            const glm::vec3 face = glm::cross(b - a, c - a);
            if (glm::length(face) < 1e-9f) continue;
            const glm::vec3 vn = m.normals[m.indices[t]] + m.normals[m.indices[t + 1]] + m.normals[m.indices[t + 2]];
            agree += glm::dot(face, vn) > 0.0f ? 1 : 0, ++total;
        }
        EXPECT_GE(static_cast<double>(agree), 0.99 * static_cast<double>(total));
    }
    for (const Object& o : s.objects) {
        ASSERT_GE(o.mesh, 0);
        ASSERT_LT(static_cast<size_t>(o.mesh), s.meshes.size());
    }
}

TEST_F(StreetTest, MaterialsAndTextures) {
    const Scene& s = scene();
    ASSERT_GE(s.textures.size(), 10u);
    for (const Texture& t : s.textures) {
        EXPECT_TRUE(t.width == 256 || t.width == 512) << t.name;
        EXPECT_EQ(t.width, t.height) << t.name;
        EXPECT_EQ(t.texels.size(), static_cast<size_t>(t.width) * t.height) << t.name;
        // Not a flat colour.
        EXPECT_NE(*std::min_element(t.texels.begin(), t.texels.end()), *std::max_element(t.texels.begin(), t.texels.end())) << t.name;
    }
    int masked = 0, emissive = 0, normalMapped = 0;
    std::set<std::string> names;
    for (const Material& m : s.materials) {
        names.insert(m.name);
        for (int t : {m.albedoTexture, m.normalTexture}) {
            EXPECT_GE(t, -1) << m.name;
            EXPECT_LT(t, static_cast<int>(s.textures.size())) << m.name;
        }
        if (m.normalTexture >= 0) {
            ++normalMapped;
            EXPECT_FALSE(s.textures[static_cast<size_t>(m.normalTexture)].srgb) << m.name;
        }
        if (m.albedoTexture >= 0) {
            EXPECT_TRUE(s.textures[static_cast<size_t>(m.albedoTexture)].srgb) << m.name;
        }
        masked += m.alphaMask ? 1 : 0;
        emissive += glm::length(m.emissive) > 0.0f ? 1 : 0;
        EXPECT_GE(m.specPower, 1.0f);
        EXPECT_LE(m.specPower, 2048.0f);
        EXPECT_GE(m.specIntensity, 0.0f);
        EXPECT_LE(m.specIntensity, 1.0f);
    }
    EXPECT_GE(masked, 1);
    EXPECT_GE(emissive, 2);
    EXPECT_GE(normalMapped, 3);
    for (const char* n : {"brick", "plaster", "asphalt", "rusted_metal", "wood", "sandbag", "window_glass"})
        EXPECT_TRUE(names.count(n)) << n;
    // The fence's texture really has holes.
    for (const Material& m : s.materials)
        if (m.alphaMask) {
            const Texture& t = s.textures[static_cast<size_t>(m.albedoTexture)];
            size_t clear = 0;
            for (uint32_t texel : t.texels) clear += (texel >> 24) == 0 ? 1 : 0;
            EXPECT_GT(clear, t.texels.size() / 10) << m.name;
            EXPECT_LT(clear, t.texels.size()) << m.name;
        }
}

TEST_F(StreetTest, LightRig) {
    int points = 0, spots = 0, frankensteins = 0, shadowed = 0;
    for (const Light& l : scene().lights) {
        SCOPED_TRACE(l.name);
        points += l.type == LightType::kPoint;
        spots += l.type == LightType::kSpot;
        frankensteins += l.type == LightType::kFrankenstein;
        shadowed += l.castsShadows;
        EXPECT_GE(l.range, 1.5f);
        EXPECT_LE(l.range, 25.0f);
        EXPECT_GT(l.intensity, 0.0f);
        EXPECT_TRUE(finite(l.position));
        EXPECT_GT(l.minShadowSize, 0.0f);
        EXPECT_GT(l.casterBias, 0.0f);
        if (l.type != LightType::kPoint) {
            EXPECT_NEAR(glm::length(l.direction), 1.0f, 1e-4f);
            EXPECT_LT(l.innerCone, l.outerCone);
        }
    }
    EXPECT_GE(points, 100);
    EXPECT_GE(spots, 20);
    EXPECT_EQ(frankensteins, 2);
    EXPECT_GE(shadowed, 5);
    for (const Light& l : scene().lights)
        if (l.type == LightType::kFrankenstein) {
            EXPECT_TRUE(l.castsShadows);
        }
}

TEST_F(StreetTest, SunSkyAndCameras) {
    const Scene& s = scene();
    EXPECT_NEAR(glm::length(s.sun.direction), 1.0f, 1e-5f);
    const float elevation = std::asin(s.sun.direction.y);
    EXPECT_GT(elevation, 0.2f);  // above the horizon...
    EXPECT_LT(elevation, 0.7f);  // ...but low: long shadows
    EXPECT_GT(s.sun.color.r, s.sun.color.b) << "a warm evening sun";

    ASSERT_GE(s.cameras.size(), 2u);
    const Camera& c = s.cameras[0];
    EXPECT_EQ(c.name, "street");
    EXPECT_NEAR(c.yfov, 1.0472f, 0.01f);
    EXPECT_FLOAT_EQ(c.znear, 0.1f);
    EXPECT_NEAR(c.zfar, 300.0f, 1.0f);
    EXPECT_NEAR(c.world[3].y, 1.7f, 0.05f);
    const glm::vec3 forward = -glm::vec3(c.world[2]);
    EXPECT_LT(forward.z, -0.9f) << "looks down the street (−Z)";
    std::set<std::string> names;
    for (const Camera& cam : s.cameras) names.insert(cam.name);
    EXPECT_EQ(names.size(), s.cameras.size());
}

TEST_F(StreetTest, MovingObjects) {
    int moving = 0;
    for (size_t i = 0; i < scene().objects.size(); ++i) {
        const Object& o = scene().objects[i];
        if (!o.dynamic) continue;
        const bool motion = glm::length(o.motion.amplitude) > 0.0f && o.motion.frequency > 0.0f;
        const bool spin = o.motion.spin != 0.0f;
        EXPECT_TRUE(motion || spin) << o.name;
        const glm::mat4 a = scene().objectWorld(i, 0.0), b = scene().objectWorld(i, 0.37);
        float diff = 0.0f;
        for (int col = 0; col < 4; ++col) diff += glm::length(a[col] - b[col]);
        EXPECT_GT(diff, 1e-3f) << o.name << " does not move";
        ++moving;
    }
    EXPECT_GE(moving, 4);
}

}  // namespace
}  // namespace cf::render
