// The glTF loader against real files (Debian's assimp-testmodels), against small files written
// here to break one rule each, and against mutated files (no crash under ASan/UBSan); the
// exporter by a round trip through .glb and .gltf.
#include "renderer/gltf.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <stb/stb_image.h>

#include "tangents.h"

namespace cf::render {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const fs::path kModels = "/usr/share/assimp/models/glTF2";

#define REQUIRE_MODELS() \
    if (!fs::is_directory(kModels)) GTEST_SKIP() << kModels << " is absent (Debian package assimp-testmodels)"

std::string model(const std::string& relative) { return (kModels / relative).string(); }

bool contains(const std::string& haystack, const std::string& needle) { return haystack.find(needle) != std::string::npos; }

// The error of loading `path`, which must fail with kBadInput.
cf::Error loadError(const std::string& path) {
    cf::Result<Scene> r = loadGltf(path);
    if (r.ok()) {
        ADD_FAILURE() << path << " loaded, expected an error";
        return {};
    }
    EXPECT_EQ(r.error().code, ExitCode::kBadInput) << r.error().message();
    return r.error();
}

// `where` is "<file>: <field>" and `why` holds `reason`.
void expectError(const std::string& path, const std::string& field, const std::string& reason) {
    const cf::Error e = loadError(path);
    EXPECT_EQ(e.where, field.empty() ? path : path + ": " + field) << e.message();
    EXPECT_TRUE(contains(e.why, reason)) << "why: " << e.why << "\nexpected to contain: " << reason;
}

class GltfFiles : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        m_dir = fs::temp_directory_path() / ("cellframe_gltf_" + std::to_string(::getpid()) + "_" + info->name());
        fs::remove_all(m_dir);
        fs::create_directories(m_dir);
        writeTriangleBin();
    }
    void TearDown() override { fs::remove_all(m_dir); }

    std::string path(const std::string& name) const { return (m_dir / name).string(); }

    std::string write(const std::string& name, const std::string& text) const {
        std::ofstream(path(name), std::ios::binary) << text;
        return path(name);
    }
    std::string write(const std::string& name, const json& j) const { return write(name, j.dump()); }

    // tri.bin: positions (0,0,0) (1,0,0) (0,1,0), then u16 indices 0 1 2 and two bytes of padding.
    void writeTriangleBin() const {
        const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
        const uint16_t indices[4] = {0, 1, 2, 0};
        std::ofstream f(path("tri.bin"), std::ios::binary);
        f.write(reinterpret_cast<const char*>(positions), sizeof positions);
        f.write(reinterpret_cast<const char*>(indices), sizeof indices);
    }

    // A valid one-triangle file each test breaks in one place.
    static json triangle() {
        return json::parse(R"({
          "asset": {"version": "2.0"},
          "scene": 0, "scenes": [{"nodes": [0]}],
          "nodes": [{"mesh": 0}],
          "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
          "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
          "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                          {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
          "buffers": [{"byteLength": 44, "uri": "tri.bin"}]
        })");
    }

    fs::path m_dir;
};

// ---- real files ------------------------------------------------------------------------------

TEST(GltfLoad, BoxTexturedMapsGeometryMaterialAndTexture) {
    REQUIRE_MODELS();
    const std::string file = model("BoxTextured-glTF/BoxTextured.gltf");
    cf::Result<Scene> r = loadGltf(file);
    ASSERT_TRUE(r) << r.error().message();
    const Scene& s = *r;
    EXPECT_EQ(s.source, file);
    ASSERT_EQ(s.meshes.size(), 1u);
    ASSERT_EQ(s.objects.size(), 1u);
    EXPECT_EQ(s.meshes[0].positions.size(), 24u);
    EXPECT_EQ(s.meshes[0].indices.size(), 36u);
    EXPECT_EQ(s.meshes[0].uvs.size(), 24u);
    for (const glm::vec3& n : s.meshes[0].normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-5f);
    EXPECT_EQ(s.meshes[0].bounds.min, glm::vec3(-0.5f));
    EXPECT_EQ(s.meshes[0].bounds.max, glm::vec3(0.5f));
    // The root node's matrix turns +Y into −Z.
    const glm::vec4 y = s.objects[0].world * glm::vec4(0, 1, 0, 0);
    EXPECT_NEAR(y.z, -1.0f, 1e-6f);
    EXPECT_NEAR(y.y, 0.0f, 1e-6f);

    ASSERT_EQ(s.materials.size(), 1u);
    const Material& m = s.materials[0];
    EXPECT_EQ(m.name, "Texture");
    EXPECT_EQ(m.albedo, glm::vec3(1.0f));
    EXPECT_FLOAT_EQ(m.specIntensity, 0.04f);  // metallicFactor 0
    EXPECT_FLOAT_EQ(m.specPower, 1.0f);       // roughnessFactor 1 (default)
    EXPECT_FALSE(m.alphaMask);
    ASSERT_EQ(m.albedoTexture, 0);
    EXPECT_EQ(m.normalTexture, -1);

    // Texels match an independent decode of the PNG: 0xAARRGGBB, row 0 at the top.
    ASSERT_EQ(s.textures.size(), 1u);
    const Texture& t = s.textures[0];
    EXPECT_TRUE(t.srgb);
    int w = 0, h = 0, n = 0;
    uint8_t* png = stbi_load(model("BoxTextured-glTF/CesiumLogoFlat.png").c_str(), &w, &h, &n, 4);
    ASSERT_NE(png, nullptr);
    ASSERT_EQ(t.width, static_cast<uint32_t>(w));
    ASSERT_EQ(t.height, static_cast<uint32_t>(h));
    for (size_t i : {size_t{0}, static_cast<size_t>(w) * 37 + 100, t.texels.size() - 1}) {
        const uint8_t* p = png + i * 4;
        const uint32_t expect = uint32_t{p[3]} << 24 | uint32_t{p[0]} << 16 | uint32_t{p[1]} << 8 | p[2];
        EXPECT_EQ(t.texels[i], expect) << "texel " << i;
    }
    stbi_image_free(png);
}

TEST(GltfLoad, BinaryEmbeddedAndSeparateBoxesAreTheSameScene) {
    REQUIRE_MODELS();
    cf::Result<Scene> a = loadGltf(model("BoxTextured-glTF/BoxTextured.gltf"));
    cf::Result<Scene> b = loadGltf(model("BoxTextured-glTF-Binary/BoxTextured.glb"));
    cf::Result<Scene> c = loadGltf(model("BoxTextured-glTF-Embedded/BoxTextured.gltf"));
    ASSERT_TRUE(a) << a.error().message();
    ASSERT_TRUE(b) << b.error().message();
    ASSERT_TRUE(c) << c.error().message();
    for (const Scene* s : {&*b, &*c}) {
        ASSERT_EQ(s->meshes.size(), 1u);
        EXPECT_EQ(s->meshes[0].positions, a->meshes[0].positions);
        EXPECT_EQ(s->meshes[0].indices, a->meshes[0].indices);
        EXPECT_EQ(s->meshes[0].uvs, a->meshes[0].uvs);
        ASSERT_EQ(s->textures.size(), 1u);
        EXPECT_EQ(s->textures[0].texels, a->textures[0].texels);
        EXPECT_EQ(s->objects[0].world, a->objects[0].world);
    }
}

TEST(GltfLoad, TwoCylinderEngineHoldsTheSceneInvariants) {
    REQUIRE_MODELS();
    cf::Result<Scene> r = loadGltf(model("2CylinderEngine-glTF-Binary/2CylinderEngine.glb"));
    ASSERT_TRUE(r) << r.error().message();
    const Scene& s = *r;
    EXPECT_EQ(s.meshes.size(), 34u);  // 29 meshes, some with several primitives
    EXPECT_EQ(s.objects.size(), 115u);
    EXPECT_EQ(s.cameras.size(), 1u);
    EXPECT_EQ(s.triangleCount(), 121496u);
    const Bounds b = s.worldBounds();
    ASSERT_FALSE(b.empty());
    EXPECT_TRUE(std::isfinite(b.radius()) && b.radius() > 1.0f);
    for (const Mesh& m : s.meshes) {
        ASSERT_EQ(m.normals.size(), m.positions.size());
        ASSERT_EQ(m.indices.size() % 3, 0u);
        for (uint32_t i : m.indices) ASSERT_LT(i, m.positions.size());
        for (const glm::vec3& n : m.normals) ASSERT_NEAR(glm::length(n), 1.0f, 1e-4f);
        ASSERT_GE(m.material, 0);
        ASSERT_LT(static_cast<size_t>(m.material), s.materials.size());
    }
}

TEST(GltfLoad, CamerasFollowTheSpecAndSelectByIndexOrName) {
    REQUIRE_MODELS();
    cf::Result<Scene> r = loadGltf(model("cameras/Cameras.gltf"));
    ASSERT_TRUE(r) << r.error().message();
    const Scene& s = *r;
    ASSERT_EQ(s.cameras.size(), 2u);
    const Camera& p = s.cameras[0];
    EXPECT_TRUE(p.perspective);
    EXPECT_FLOAT_EQ(p.yfov, 0.7f);
    EXPECT_FLOAT_EQ(p.aspect, 1.0f);
    EXPECT_FLOAT_EQ(p.znear, 0.01f);
    EXPECT_FLOAT_EQ(p.zfar, 100.0f);
    EXPECT_EQ(glm::vec3(p.world[3]), glm::vec3(0.5f, 0.5f, 3.0f));
    const Camera& o = s.cameras[1];
    EXPECT_FALSE(o.perspective);
    EXPECT_FLOAT_EQ(o.xmag, 1.0f);
    EXPECT_FLOAT_EQ(o.ymag, 1.0f);
    EXPECT_FLOAT_EQ(o.zfar, 100.0f);
    EXPECT_EQ(p.name, "camera0");  // neither camera nor node is named
    EXPECT_EQ(o.name, "camera1");

    cf::Result<size_t> byIndex = selectCamera(s, "1");
    ASSERT_TRUE(byIndex);
    EXPECT_EQ(*byIndex, 1u);
    cf::Result<size_t> byName = selectCamera(s, "camera0");
    ASSERT_TRUE(byName);
    EXPECT_EQ(*byName, 0u);
    for (const char* bad : {"2", "nope", "", "99999999999999999999"}) {
        cf::Result<size_t> e = selectCamera(s, bad);
        ASSERT_FALSE(e) << bad;
        EXPECT_EQ(e.error().code, ExitCode::kUsage);
        EXPECT_TRUE(contains(e.error().why, "0 'camera0', 1 'camera1'")) << e.error().why;
    }
    Scene none;
    cf::Result<size_t> e = selectCamera(none, "0");
    ASSERT_FALSE(e);
    EXPECT_TRUE(contains(e.error().why, "no cameras"));
}

TEST(GltfLoad, StripsAndFansBecomeListsWithOneWindingAndLinesAreSkipped) {
    REQUIRE_MODELS();
    const std::string dir = "glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_";
    // 04/11 strips, 05/12 fans, 06/13/14/15 lists (u32, u8, u16 indices): every one a +Z quad.
    for (const char* n : {"04", "05", "06", "11", "12", "13", "14", "15"}) {
        GltfLoadReport report;
        cf::Result<Scene> r = loadGltf(model(dir + n + ".gltf"), report);
        ASSERT_TRUE(r) << r.error().message();
        ASSERT_EQ(r->meshes.size(), 1u) << n;
        const Mesh& m = r->meshes[0];
        EXPECT_EQ(m.triangleCount(), 2u) << n;
        EXPECT_EQ(report.normalsComputed, 1u) << n;  // no NORMAL: flat normals, de-indexed
        EXPECT_EQ(m.positions.size(), 6u) << n;
        for (const glm::vec3& normal : m.normals) EXPECT_NEAR(normal.z, 1.0f, 1e-6f) << n;
        const bool strip = std::string(n) == "04" || std::string(n) == "05" || std::string(n) == "11" || std::string(n) == "12";
        EXPECT_EQ(report.stripsConverted, strip ? 1u : 0u) << n;
    }
    for (const char* n : {"00", "01", "02", "03", "07", "08", "09", "10"}) {
        GltfLoadReport report;
        cf::Result<Scene> r = loadGltf(model(dir + n + ".gltf"), report);
        ASSERT_TRUE(r) << r.error().message();
        EXPECT_TRUE(r->objects.empty()) << n;
        EXPECT_EQ(report.primitivesSkipped, 1u) << n;
    }
}

TEST(GltfLoad, ZeroNormalsAreRepairedAndMissingTangentsComputed) {
    REQUIRE_MODELS();
    GltfLoadReport report;
    cf::Result<Scene> r = loadGltf(model("BoxBadNormals-glTF-Binary/BoxBadNormals.glb"), report);
    ASSERT_TRUE(r) << r.error().message();
    for (const glm::vec3& n : r->meshes[0].normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-5f);
    ASSERT_FALSE(report.notes.empty());

    GltfLoadReport clearCoat;
    cf::Result<Scene> c = loadGltf(model("ClearCoat-glTF/ClearCoatTest.gltf"), clearCoat);
    ASSERT_TRUE(c) << c.error().message();
    EXPECT_GT(clearCoat.tangentsComputed, 0u);
    for (const Mesh& m : c->meshes) {
        if (c->materials[static_cast<size_t>(m.material)].normalTexture < 0) continue;
        ASSERT_EQ(m.tangents.size(), m.positions.size());
        for (size_t i = 0; i < m.tangents.size(); ++i) {
            EXPECT_NEAR(glm::length(glm::vec3(m.tangents[i])), 1.0f, 1e-4f);
            EXPECT_NEAR(glm::dot(glm::vec3(m.tangents[i]), m.normals[i]), 0.0f, 1e-4f);
            EXPECT_EQ(std::fabs(m.tangents[i].w), 1.0f);
        }
        EXPECT_FALSE(c->textures[static_cast<size_t>(c->materials[static_cast<size_t>(m.material)].normalTexture)].srgb);
    }
}

// ---- Tangents: glTF's convention, B = cross(N, T.xyz) · T.w pointing towards decreasing v ----

// A quad in the XY plane facing +Z, its texture upright as seen from +Z: u runs along +X and v
// (glTF's, from the image's top row down) along −Y. mirrorU maps u → 1 − u, as a symmetric model
// sharing one half of a texture does.
Mesh texturedQuad(bool mirrorU) {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    m.normals.assign(4, {0, 0, 1});
    m.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    if (mirrorU)
        for (glm::vec2& uv : m.uvs) uv.x = 1.0f - uv.x;
    m.indices = {0, 1, 2, 0, 2, 3};
    return m;
}

TEST(GltfTangents, FollowTheSpecsHandednessOnAnUprightAndAMirroredQuad) {
    // Upright: T = +X, and B = cross(+Z, +X) · w must be "up" in the image (decreasing v) = +Y.
    Mesh upright = texturedQuad(false);
    computeTangents(upright);
    ASSERT_EQ(upright.tangents.size(), 4u);
    for (const glm::vec4& t : upright.tangents) {
        EXPECT_NEAR(glm::dot(glm::vec3(t), glm::vec3(1, 0, 0)), 1.0f, 1e-6f);
        EXPECT_EQ(t.w, 1.0f);
    }
    // Mirrored: T = −X, cross(+Z, −X) = −Y, so w = −1 keeps B pointing at +Y (decreasing v).
    Mesh mirrored = texturedQuad(true);
    computeTangents(mirrored);
    ASSERT_EQ(mirrored.tangents.size(), 4u);
    for (const glm::vec4& t : mirrored.tangents) {
        EXPECT_NEAR(glm::dot(glm::vec3(t), glm::vec3(-1, 0, 0)), 1.0f, 1e-6f);
        EXPECT_EQ(t.w, -1.0f);
        const glm::vec3 b = glm::cross(glm::vec3(0, 0, 1), glm::vec3(t)) * t.w;
        EXPECT_NEAR(b.y, 1.0f, 1e-6f);
    }
}

// tests/renderer/data/tangent_sphere.gltf (made by make_tangent_sphere.py with Blender's glTF
// exporter, an independent MikkTSpace implementation): a smooth UV sphere, normal-mapped, whose
// −X half has mirrored UVs. Loaded with its TANGENT attribute removed, the loader computes
// tangents; they must match the exporter's: w exactly, the direction within a few degrees
// (MikkTSpace weights the faces around a vertex by angle, Lengyel's sum by UV area).
TEST(GltfTangents, ComputedTangentsMatchBlendersOnAHalfMirroredSphere) {
    const fs::path file = fs::path(CELLFRAME_SOURCE_DIR) / "tests/renderer/data/tangent_sphere.gltf";
    GltfLoadReport withReport;
    cf::Result<Scene> with = loadGltf(file.string(), withReport);
    ASSERT_TRUE(with) << with.error().message();
    EXPECT_EQ(withReport.tangentsComputed, 0u);

    std::ifstream in(file);
    json j = json::parse(in);
    size_t removed = 0;
    for (json& mesh : j["meshes"])
        for (json& prim : mesh["primitives"]) removed += prim["attributes"].erase("TANGENT");
    ASSERT_EQ(removed, 1u);
    const fs::path dir = fs::temp_directory_path() / ("cellframe_tangents_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path stripped = dir / "tangent_sphere_no_tangent.gltf";
    std::ofstream(stripped) << j.dump();
    GltfLoadReport withoutReport;
    cf::Result<Scene> without = loadGltf(stripped.string(), withoutReport);
    fs::remove_all(dir);
    ASSERT_TRUE(without) << without.error().message();
    EXPECT_EQ(withoutReport.tangentsComputed, 1u);

    ASSERT_EQ(with->meshes.size(), 1u);
    ASSERT_EQ(without->meshes.size(), 1u);
    const Mesh& reference = with->meshes[0];
    const Mesh& computed = without->meshes[0];
    ASSERT_EQ(computed.positions.size(), reference.positions.size());
    ASSERT_EQ(computed.tangents.size(), reference.tangents.size());
    const size_t n = reference.tangents.size();
    ASSERT_GT(n, 300u);
    size_t sameW = 0, close = 0, plusX = 0, minusX = 0;
    float worst = 1.0f;
    for (size_t i = 0; i < n; ++i) {
        const float d = glm::dot(glm::vec3(computed.tangents[i]), glm::vec3(reference.tangents[i]));
        worst = std::min(worst, d);
        close += d > 0.9986f ? 1 : 0;  // within 3°
        sameW += computed.tangents[i].w == reference.tangents[i].w ? 1 : 0;
        // The mirrored half is left-handed in both: w = −1 where x < 0, +1 where x > 0.
        const float x = reference.positions[i].x;
        if (x > 1e-3f) {
            ++plusX;
            EXPECT_EQ(reference.tangents[i].w, 1.0f) << "vertex " << i;
            EXPECT_EQ(computed.tangents[i].w, 1.0f) << "vertex " << i;
        } else if (x < -1e-3f) {
            ++minusX;
            EXPECT_EQ(reference.tangents[i].w, -1.0f) << "vertex " << i;
            EXPECT_EQ(computed.tangents[i].w, -1.0f) << "vertex " << i;
        }
    }
    EXPECT_EQ(sameW, n);
    EXPECT_EQ(close, n) << "worst dot " << worst;
    EXPECT_GT(plusX, n / 4);
    EXPECT_GT(minusX, n / 4);
}

TEST(GltfLoad, SceneWithoutNodesIsEmptyButValid) {
    REQUIRE_MODELS();
    cf::Result<Scene> r = loadGltf(model("TestNoRootNode/SceneWithoutNodes.gltf"));
    ASSERT_TRUE(r) << r.error().message();
    EXPECT_TRUE(r->objects.empty());
    EXPECT_TRUE(r->cameras.empty());
}

// ---- the bad files of assimp-testmodels: each names its file, field and reason ---------------

TEST(GltfBadFiles, IndexOutOfRange) {
    REQUIRE_MODELS();
    expectError(model("IndexOutOfRange/IndexOutOfRange.gltf"), "meshes[0].primitives[0].indices",
                "indices[0] = 255 >= vertex count 24");
    expectError(model("IndexOutOfRange/AllIndicesOutOfRange.gltf"), "meshes[0].primitives[0].indices",
                ">= vertex count 24");
}

TEST(GltfBadFiles, SchemaFailures) {
    REQUIRE_MODELS();
    expectError(model("SchemaFailures/sceneWrongType.gltf"), "scene", "expected a non-negative integer, got a string");
}

TEST(GltfBadFiles, WrongTypes) {
    REQUIRE_MODELS();
    expectError(model("wrongTypes/badArray.gltf"), "meshes[0].primitives", "expected an array, got an object");
    expectError(model("wrongTypes/badExtension.gltf"),
                "materials[0].pbrMetallicRoughness.baseColorTexture.extensions.KHR_texture_transform",
                "expected an object, got a string");
    expectError(model("wrongTypes/badNumber.gltf"), "materials[0].normalTexture.scale", "expected a number, got a string");
    expectError(model("wrongTypes/badObject.gltf"), "materials[0].pbrMetallicRoughness", "expected an object, got an array");
    expectError(model("wrongTypes/badString.gltf"), "scenes[0].name", "expected a string, got an integer");
    expectError(model("wrongTypes/badUint.gltf"), "materials[0].pbrMetallicRoughness.baseColorTexture.index",
                "expected a non-negative integer, got -1");
}

TEST(GltfBadFiles, MissingBin) {
    REQUIRE_MODELS();
    expectError(model("MissingBin/BoxTextured.gltf"), "buffers[0].uri", "'BoxTextured0.bin' not found");
}

TEST(GltfBadFiles, RecursiveNodes) {
    REQUIRE_MODELS();
    expectError(model("RecursiveNodes/RecursiveNodes.gltf"), "nodes[1].children[0]", "the node hierarchy has a cycle");
}

TEST(GltfBadFiles, BoxWithInfinites) {
    REQUIRE_MODELS();
    expectError(model("BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb"), "meshes[0].primitives[0].attributes.POSITION",
                "element 0 component 0 is -inf");
}

TEST(GltfBadFiles, OthersOfTheSet) {
    REQUIRE_MODELS();
    expectError(model("draco/2CylinderEngine.gltf"), "extensionsRequired[0]", "KHR_draco_mesh_compression");
    expectError(model("TestNoRootNode/NoScene.gltf"), "scene", "index 0 is out of range: the file has 0 scenes");
    expectError(model("IncorrectVertexArrays/Cube.gltf"), "bufferViews[2]", "> buffers[0].byteLength 514");
}

// ---- one broken rule per file ----------------------------------------------------------------

TEST_F(GltfFiles, TheBaseTriangleLoads) {
    GltfLoadReport report;
    cf::Result<Scene> r = loadGltf(write("tri.gltf", triangle()), report);
    ASSERT_TRUE(r) << r.error().message();
    ASSERT_EQ(r->meshes.size(), 1u);
    EXPECT_EQ(r->meshes[0].triangleCount(), 1u);
    EXPECT_EQ(r->meshes[0].normals[0], glm::vec3(0, 0, 1));
    EXPECT_EQ(report.normalsComputed, 1u);
    ASSERT_EQ(r->materials.size(), 1u);  // the spec's default material
    EXPECT_FLOAT_EQ(r->materials[0].specIntensity, 1.0f);
    EXPECT_TRUE(r->cameras.empty());  // no camera added: the caller frames the scene
}

TEST_F(GltfFiles, ReferencesOutOfRange) {
    json j = triangle();
    j["meshes"][0]["primitives"][0]["material"] = 3;
    expectError(write("a.gltf", j), "meshes[0].primitives[0].material", "index 3 is out of range: the file has 0 materials");
    j = triangle();
    j["nodes"][0]["children"] = {5};
    expectError(write("b.gltf", j), "nodes[0].children[0]", "the file has 1 node");
    j = triangle();
    j["scenes"][0]["nodes"] = {0, 1};
    expectError(write("c.gltf", j), "scenes[0].nodes[1]", "index 1 is out of range");
    j = triangle();
    j["accessors"][1]["bufferView"] = 9;
    expectError(write("d.gltf", j), "accessors[1].bufferView", "the file has 2 bufferViews");
    j = triangle();
    j["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 7;
    expectError(write("e.gltf", j), "meshes[0].primitives[0].attributes.NORMAL", "the file has 2 accessors");
    j = triangle();
    j["nodes"][0]["camera"] = 0;
    expectError(write("f.gltf", j), "nodes[0].camera", "the file has 0 cameras");
    j = triangle();
    j["bufferViews"][0]["buffer"] = 1;
    expectError(write("g.gltf", j), "bufferViews[0].buffer", "the file has 1 buffer");
}

TEST_F(GltfFiles, ByteRangesAreChecked) {
    json j = triangle();
    j["accessors"][0]["count"] = 4;
    expectError(write("a.gltf", j), "accessors[0]", "needs 48 bytes > bufferViews[0].byteLength 36");
    j = triangle();
    j["bufferViews"][1]["byteLength"] = 100;
    expectError(write("b.gltf", j), "bufferViews[1]", "= 136 > buffers[0].byteLength 44");
    j = triangle();
    j["buffers"][0]["byteLength"] = 400;  // the .bin has 44 bytes
    EXPECT_TRUE(contains(loadError(write("c.gltf", j)).why, "File size mismatch")) << loadError(path("c.gltf")).why;
    j = triangle();
    j["accessors"][0]["byteOffset"] = 2;
    expectError(write("d.gltf", j), "accessors[0].byteOffset", "not aligned");
    j = triangle();
    j["bufferViews"][0]["byteStride"] = 8;
    expectError(write("e.gltf", j), "bufferViews[0].byteStride", "byteStride 8 < element size 12");
}

TEST_F(GltfFiles, FormatsAndCountsAreChecked) {
    json j = triangle();
    j["accessors"][0]["componentType"] = 5123;
    expectError(write("a.gltf", j), "accessors[0].componentType", "UNSIGNED_SHORT is not allowed here");
    j = triangle();
    j["accessors"][1]["type"] = "VEC2";
    expectError(write("b.gltf", j), "accessors[1].type", "expected SCALAR");
    j = triangle();
    j["accessors"][1]["componentType"] = 1234;
    expectError(write("c.gltf", j), "accessors[1].componentType", "1234 is not a glTF component type");
    j = triangle();
    j["accessors"].push_back({{"bufferView", 0}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}});
    j["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 2;
    expectError(write("d.gltf", j), "meshes[0].primitives[0].attributes.NORMAL", "count 2 != POSITION count 3");
    j = triangle();
    j["accessors"][0]["sparse"] = {{"count", 1},
                                   {"indices", {{"bufferView", 1}, {"componentType", 5123}}},
                                   {"values", {{"bufferView", 0}}}};
    const cf::Error e = loadError(write("e.gltf", j));
    EXPECT_EQ(e.where, path("e.gltf") + ": accessors[0].sparse");
    EXPECT_TRUE(contains(e.why, "sparse accessors are not supported"));
    j = triangle();
    j["accessors"][0].erase("bufferView");  // zeros: allowed, but not in unbounded numbers
    j["accessors"][0]["count"] = (1 << 20) + 1;
    j["meshes"][0]["primitives"][0].erase("indices");
    expectError(write("z.gltf", j), "accessors[0].count", "without a bufferView (at most 1048576)");
    j = triangle();
    j["meshes"][0]["primitives"][0].erase("attributes");
    expectError(write("f.gltf", j), "meshes[0].primitives[0].attributes", "required property is missing");
    j = triangle();
    j["meshes"][0]["primitives"][0]["attributes"] = {{"NORMAL", 0}};
    expectError(write("g.gltf", j), "meshes[0].primitives[0].attributes.POSITION", "required attribute is missing");
}

TEST_F(GltfFiles, NodeGraphRules) {
    json j = triangle();
    j["nodes"] = json::parse(R"([{"children": [2]}, {"children": [2]}, {"mesh": 0}])");
    j["scenes"][0]["nodes"] = {0, 1};
    expectError(write("a.gltf", j), "nodes[1].children[0]", "node 2 already has parent node 0");
    j = triangle();
    j["nodes"] = json::parse(R"([{"children": [1]}, {"mesh": 0}])");
    j["scenes"][0]["nodes"] = {0, 1};
    expectError(write("b.gltf", j), "scenes[0].nodes[1]", "node 1 is not a root node (it is a child of node 0)");
    j = triangle();
    j["nodes"] = json::parse(R"([{"children": [0]}])");
    expectError(write("c.gltf", j), "nodes[0].children[0]", "its own child");
    // A chain of 10000 nodes: no recursion limit, every transform applied.
    j = triangle();
    j["nodes"] = json::array();
    for (int i = 0; i < 10000; ++i)
        j["nodes"].push_back(i + 1 < 10000 ? json{{"children", {i + 1}}, {"translation", {0.001, 0, 0}}} : json{{"mesh", 0}});
    cf::Result<Scene> r = loadGltf(write("d.gltf", j));
    ASSERT_TRUE(r) << r.error().message();
    EXPECT_NEAR(r->objects[0].world[3].x, 9.999f, 1e-2f);
}

TEST_F(GltfFiles, NonFiniteValuesAndFactorsOutOfRange) {
    json j = triangle();
    j["nodes"][0]["translation"] = {1e39, 0, 0};  // finite as a double, infinite as a float
    expectError(write("a.gltf", j), "nodes[0]", "not finite as floats");
    j = triangle();
    j["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1e39, 1};
    expectError(write("b.gltf", j), "nodes[0].matrix", "element 14 is not finite");
    std::string text = triangle().dump();
    text.replace(text.find("\"count\":3"), 9, "\"count\":1e999");
    EXPECT_TRUE(contains(loadError(write("c.gltf", text)).why, "number overflow"));
    j = triangle();
    j["materials"] = json::parse(R"([{"pbrMetallicRoughness": {"baseColorFactor": [2, 0, 0, 1]}}])");
    expectError(write("d.gltf", j), "materials[0].pbrMetallicRoughness.baseColorFactor[0]", "2 is outside [0, 1]");
    j = triangle();
    j["materials"] = json::parse(R"([{"emissiveFactor": [0, 0], "alphaMode": "SOMETIMES"}])");
    expectError(write("e.gltf", j), "materials[0].emissiveFactor", "expected 3 numbers, got 2");
    j = triangle();
    j["nodes"][0]["rotation"] = {0, 0, 0, 0};
    expectError(write("f.gltf", j), "nodes[0].rotation", "zero length");
}

TEST_F(GltfFiles, VersionsExtensionsAndCameras) {
    json j = triangle();
    j["asset"]["version"] = "1.0";
    expectError(write("a.gltf", j), "asset.version", "version '1.0' is not 2.x");
    j = triangle();
    j["asset"]["version"] = "2.1";  // forward compatible
    EXPECT_TRUE(loadGltf(write("b.gltf", j)));
    j = triangle();
    j.erase("asset");
    expectError(write("c.gltf", j), "asset", "required property is missing");
    j = triangle();
    j["extensionsRequired"] = {"KHR_texture_transform"};
    expectError(write("d.gltf", j), "extensionsRequired[0]", "KHR_texture_transform, which is not supported");
    j = triangle();
    j["cameras"] = json::parse(R"([{"type": "perspective", "perspective": {"yfov": 0.5, "znear": 1, "zfar": 0.5}}])");
    expectError(write("e.gltf", j), "cameras[0].perspective.zfar", "zfar 0.5 <= znear 1");
    j = triangle();
    j["cameras"] = json::parse(R"([{"type": "fisheye"}])");
    expectError(write("f.gltf", j), "cameras[0].type", "'fisheye' is not perspective or orthographic");
    j = triangle();
    j["cameras"] = json::parse(R"([{"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0}}])");
    expectError(write("g.gltf", j), "cameras[0].orthographic.zfar", "required property is missing");
}

TEST_F(GltfFiles, TexturesThatFailToLoadAreErrors) {
    json j = triangle();
    j["materials"] = json::parse(R"([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}])");
    j["meshes"][0]["primitives"][0]["material"] = 0;
    j["textures"] = json::parse(R"([{"source": 0}])");
    j["images"] = json::parse(R"([{"uri": "data:image/png;base64,iVBORw0KGgoAAAANSUhEUg=="}])");  // a truncated PNG
    const cf::Error e = loadError(write("a.gltf", j));
    EXPECT_EQ(e.where, path("a.gltf") + ": images[0]");
    EXPECT_EQ(e.what, "cannot load glTF texture");
    EXPECT_TRUE(contains(e.why, "cannot decode the image")) << e.why;
    EXPECT_TRUE(contains(e.why, "materials[0].pbrMetallicRoughness.baseColorTexture")) << e.why;
    j["images"] = json::parse(R"([{"uri": "missing%20logo.png"}])");
    expectError(write("b.gltf", j), "images[0].uri", "'missing%20logo.png' not found");
    j["images"] = json::parse(R"([{"uri": "data:image/png;base64,"}])");  // empty data
    EXPECT_EQ(loadError(write("c.gltf", j)).code, ExitCode::kBadInput);
}

TEST_F(GltfFiles, LightsMapOntoTheScene) {
    json j = triangle();
    j["extensionsUsed"] = {"KHR_lights_punctual"};
    j["extensions"]["KHR_lights_punctual"]["lights"] = json::parse(R"([
        {"type": "point", "color": [1, 0.5, 0.25], "intensity": 4},
        {"type": "spot", "intensity": 9, "range": 7, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}},
        {"type": "directional", "color": [1, 1, 0.9], "intensity": 2.5}])");
    // Node 1 a point at (1, 2, 3); node 2 a spot turned 90° about +Y (its −Z points to −X);
    // node 3 a sun turned −90° about X (its +Z points to +Y).
    const double s = std::sqrt(0.5);
    j["nodes"].push_back({{"translation", {1, 2, 3}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
    j["nodes"].push_back({{"rotation", {0, s, 0, s}}, {"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}});
    j["nodes"].push_back({{"rotation", {-s, 0, 0, s}}, {"extensions", {{"KHR_lights_punctual", {{"light", 2}}}}}});
    j["scenes"][0]["nodes"] = {0, 1, 2, 3};
    cf::Result<Scene> r = loadGltf(write("lights.gltf", j));
    ASSERT_TRUE(r) << r.error().message();
    ASSERT_EQ(r->lights.size(), 2u);
    const Light& point = r->lights[0];
    EXPECT_EQ(point.type, LightType::kPoint);
    EXPECT_EQ(point.position, glm::vec3(1, 2, 3));
    EXPECT_EQ(point.color, glm::vec3(1, 0.5f, 0.25f));
    EXPECT_FLOAT_EQ(point.intensity, 4.0f * kGltfLightScale);
    EXPECT_FLOAT_EQ(point.range, rangeFromIntensity(point.intensity));
    EXPECT_FLOAT_EQ(point.range, 20.0f);  // sqrt(4 / 0.01)
    const Light& spot = r->lights[1];
    EXPECT_EQ(spot.type, LightType::kSpot);
    EXPECT_FLOAT_EQ(spot.range, 7.0f);
    EXPECT_FLOAT_EQ(spot.innerCone, 0.2f);
    EXPECT_FLOAT_EQ(spot.outerCone, 0.6f);
    EXPECT_NEAR(spot.direction.x, -1.0f, 1e-6f);
    EXPECT_NEAR(r->sun.direction.y, 1.0f, 1e-6f);
    EXPECT_EQ(r->sun.color, glm::vec3(1, 1, 0.9f));
    EXPECT_FLOAT_EQ(r->sun.intensity, 2.5f);
    j["extensions"]["KHR_lights_punctual"]["lights"][1]["spot"]["innerConeAngle"] = 0.8;
    expectError(write("bad.gltf", j), "extensions.KHR_lights_punctual.lights[1].spot.innerConeAngle",
                "innerConeAngle 0.8 > outerConeAngle 0.6");
}

TEST_F(GltfFiles, NotGltfAtAll) {
    expectError(path("does-not-exist.gltf"), "", "No such file or directory");
    EXPECT_EQ(loadError(path("does-not-exist.gltf")).what, "cannot read file");
    expectError(write("empty.gltf", std::string()), "", "file is empty");
    expectError(write("text.gltf", std::string("hello, world")), "", "JSON");
    expectError(write("array.gltf", std::string("[1, 2]")), "", "the top level is an array");
    expectError(write("fake.glb", std::string("{\"asset\": {}}")), "", "must start with the magic 'glTF'");
    expectError(write("short.glb", std::string("glTF\x02\0\0\0", 8)), "", "shorter than a GLB header");
    expectError(m_dir.string(), "", "it is a directory");
    std::string deep = "{\"asset\": {\"version\": \"2.0\"}, \"extras\": ";
    for (int i = 0; i < 100000; ++i) deep += "[";
    expectError(write("deep.gltf", deep), "", "nested deeper than");
}

// ---- the round trip --------------------------------------------------------------------------

Scene roundTripScene() {
    Scene s;
    Texture albedo;
    albedo.name = "bricks";
    albedo.width = 4, albedo.height = 2;
    for (uint32_t i = 0; i < 8; ++i) albedo.texels.push_back(0x80000000u | (i * 0x1F2E3Du & 0xFFFFFFu));
    Texture normal;
    normal.name = "bumps";
    normal.width = 2, normal.height = 2;
    normal.texels = {0xFF8080FF, 0xFF7F80FE, 0xFF8181FF, 0xFF80807F};
    normal.srgb = false;
    s.textures = {albedo, normal};

    Material brick;
    brick.name = "brick";
    brick.albedo = {0.8f, 0.6f, 0.4f};
    brick.albedoTexture = 0;
    brick.normalTexture = 1;
    brick.normalScale = 0.75f;
    brick.specPower = 64.0f;
    brick.specIntensity = 0.5f;
    brick.doubleSided = true;
    Material glow;
    glow.name = "glow";
    glow.albedo = {0.1f, 0.2f, 0.3f};
    glow.alpha = 0.4f;
    glow.alphaMask = true;
    glow.alphaCutoff = 0.3f;
    glow.emissive = {2.0f, 0.5f, 0.0f};  // brighter than emissiveFactor can say alone
    glow.specPower = 2048.0f;
    glow.specIntensity = 1.0f;
    s.materials = {brick, glow};

    Mesh quad;
    quad.name = "quad";
    quad.positions = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}};
    quad.normals.assign(4, {0, 1, 0});
    quad.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    quad.tangents.assign(4, {1, 0, 0, -1});
    quad.indices = {0, 2, 1, 0, 3, 2};
    quad.material = 0;
    Mesh tri;
    tri.name = "tri";
    tri.positions = {{0, 0, 0}, {0.5f, 0.1234567f, 0}, {0, 1, 3.25f}};
    tri.normals = {glm::normalize(glm::vec3(1, 1, 0)), {0, 0, 1}, {0, -1, 0}};
    tri.indices = {0, 1, 2};
    tri.material = 1;
    s.meshes = {quad, tri};
    for (Mesh& m : s.meshes) m.computeBounds();

    s.objects.resize(3);
    s.objects[0].name = "floor", s.objects[0].mesh = 0;
    s.objects[0].world = glm::translate(glm::mat4(1.0f), {0, -1, 0});
    s.objects[1].name = "sign", s.objects[1].mesh = 1;
    s.objects[1].world = glm::rotate(glm::scale(glm::mat4(1.0f), {2, 2, 2}), 0.3f, glm::vec3(0, 1, 0));
    s.objects[2].name = "sign2", s.objects[2].mesh = 1;
    s.objects[2].world = glm::translate(glm::mat4(1.0f), {5, 0, 0});

    Light point;
    point.name = "bulb", point.type = LightType::kPoint, point.position = {1, 2, 3};
    point.color = {1, 0.9f, 0.8f};
    point.intensity = 3.0f;
    point.range = 6.0f;
    Light spot;
    spot.name = "torch", spot.type = LightType::kSpot, spot.position = {0, 4, 0};
    spot.direction = glm::normalize(glm::vec3(0.3f, -1, 0.2f));
    spot.innerCone = 0.25f;
    spot.outerCone = 0.7f;
    spot.range = 12.0f;
    Light frank;
    frank.name = "frankenstein", frank.type = LightType::kFrankenstein, frank.position = {-2, 3, 1};
    frank.castsShadows = true;
    frank.intensity = 8.0f;
    s.lights = {point, spot, frank};

    Camera persp;
    persp.name = "main";
    persp.world = glm::inverse(glm::lookAt(glm::vec3(3, 2, 5), glm::vec3(0), glm::vec3(0, 1, 0)));
    persp.yfov = 0.8f;
    persp.znear = 0.05f;
    persp.zfar = 0.0f;  // infinite
    Camera ortho;
    ortho.name = "top";
    ortho.world = glm::inverse(glm::lookAt(glm::vec3(0, 10, 0), glm::vec3(0), glm::vec3(0, 0, -1)));
    ortho.perspective = false;
    ortho.xmag = 4.0f, ortho.ymag = 3.0f, ortho.znear = 0.5f, ortho.zfar = 20.0f, ortho.aspect = 4.0f / 3.0f;
    s.cameras = {persp, ortho};

    s.sun.direction = glm::normalize(glm::vec3(-0.2f, 0.9f, 0.4f));
    s.sun.color = {1, 0.8f, 0.6f};
    s.sun.intensity = 5.0f;
    s.skyColor = {0.1f, 0.2f, 0.3f};
    s.groundColor = {0.3f, 0.2f, 0.1f};
    s.ambient = {0.05f, 0.04f, 0.03f};
    return s;
}

void expectMatNear(const glm::mat4& a, const glm::mat4& b, float tolerance) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) EXPECT_NEAR(a[c][r], b[c][r], tolerance) << "[" << c << "][" << r << "]";
}

void expectSameScene(const Scene& in, const Scene& out) {
    ASSERT_EQ(out.meshes.size(), in.meshes.size());
    for (size_t i = 0; i < in.meshes.size(); ++i) {
        const Mesh& a = in.meshes[i];
        const Mesh& b = out.meshes[i];
        EXPECT_EQ(b.name, a.name);
        EXPECT_EQ(b.positions, a.positions);  // float → JSON double → float is exact
        EXPECT_EQ(b.indices, a.indices);
        EXPECT_EQ(b.uvs, a.uvs);
        EXPECT_EQ(b.tangents, a.tangents);
        ASSERT_EQ(b.normals.size(), a.normals.size());
        for (size_t v = 0; v < a.normals.size(); ++v) EXPECT_NEAR(glm::distance(a.normals[v], b.normals[v]), 0.0f, 1e-6f);
        EXPECT_EQ(b.material, a.material);
    }
    ASSERT_EQ(out.objects.size(), in.objects.size());
    for (size_t i = 0; i < in.objects.size(); ++i) {
        EXPECT_EQ(out.objects[i].name, in.objects[i].name);
        EXPECT_EQ(out.objects[i].mesh, in.objects[i].mesh);
        EXPECT_EQ(out.objects[i].world, in.objects[i].world);
    }
    ASSERT_EQ(out.materials.size(), in.materials.size());
    for (size_t i = 0; i < in.materials.size(); ++i) {
        const Material& a = in.materials[i];
        const Material& b = out.materials[i];
        EXPECT_EQ(b.name, a.name);
        EXPECT_EQ(b.albedo, a.albedo);
        EXPECT_FLOAT_EQ(b.alpha, a.alphaMask ? a.alpha : 1.0f);
        EXPECT_NEAR(b.specPower, a.specPower, a.specPower * 1e-4f);
        EXPECT_NEAR(b.specIntensity, a.specIntensity, 1e-6f);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(b.emissive[c], a.emissive[c], 1e-6f);
        EXPECT_EQ(b.alphaMask, a.alphaMask);
        if (a.alphaMask) {
            EXPECT_FLOAT_EQ(b.alphaCutoff, a.alphaCutoff);
        }
        EXPECT_EQ(b.doubleSided, a.doubleSided);
        EXPECT_FLOAT_EQ(b.normalScale, a.normalScale);
        for (auto [ta, tb] : {std::pair{a.albedoTexture, b.albedoTexture}, std::pair{a.normalTexture, b.normalTexture}}) {
            ASSERT_EQ(ta < 0, tb < 0);
            if (ta < 0) continue;
            const Texture& x = in.textures[static_cast<size_t>(ta)];
            const Texture& y = out.textures[static_cast<size_t>(tb)];
            EXPECT_EQ(y.width, x.width);
            EXPECT_EQ(y.height, x.height);
            EXPECT_EQ(y.texels, x.texels);
            EXPECT_EQ(y.srgb, x.srgb);
            EXPECT_EQ(y.name, x.name);
        }
    }
    ASSERT_EQ(out.lights.size(), in.lights.size());
    for (size_t i = 0; i < in.lights.size(); ++i) {
        const Light& a = in.lights[i];
        const Light& b = out.lights[i];
        EXPECT_EQ(b.name, a.name);
        EXPECT_EQ(b.type, a.type) << lightTypeName(a.type) << " came back as " << lightTypeName(b.type);
        EXPECT_EQ(b.position, a.position);
        EXPECT_NEAR(glm::distance(b.direction, a.direction), 0.0f, 1e-6f);
        EXPECT_EQ(b.color, a.color);
        EXPECT_FLOAT_EQ(b.intensity, a.intensity);
        EXPECT_FLOAT_EQ(b.range, a.range);
        EXPECT_EQ(b.castsShadows, a.castsShadows);
        if (a.type != LightType::kPoint) {
            EXPECT_FLOAT_EQ(b.innerCone, a.innerCone);
            EXPECT_FLOAT_EQ(b.outerCone, a.outerCone);
        }
    }
    ASSERT_EQ(out.cameras.size(), in.cameras.size());
    for (size_t i = 0; i < in.cameras.size(); ++i) {
        const Camera& a = in.cameras[i];
        const Camera& b = out.cameras[i];
        EXPECT_EQ(b.name, a.name);
        EXPECT_EQ(b.perspective, a.perspective);
        expectMatNear(b.world, a.world, 1e-6f);
        EXPECT_FLOAT_EQ(b.znear, a.znear);
        EXPECT_FLOAT_EQ(b.zfar, a.zfar);
        if (a.perspective) {
            EXPECT_FLOAT_EQ(b.yfov, a.yfov);
            EXPECT_FLOAT_EQ(b.aspect, a.aspect);
        } else {
            EXPECT_FLOAT_EQ(b.xmag, a.xmag);
            EXPECT_FLOAT_EQ(b.ymag, a.ymag);
        }
    }
    EXPECT_NEAR(glm::distance(out.sun.direction, in.sun.direction), 0.0f, 1e-6f);
    EXPECT_EQ(out.sun.color, in.sun.color);
    EXPECT_FLOAT_EQ(out.sun.intensity, in.sun.intensity);
    EXPECT_EQ(out.skyColor, in.skyColor);
    EXPECT_EQ(out.groundColor, in.groundColor);
    EXPECT_EQ(out.ambient, in.ambient);
}

TEST_F(GltfFiles, ExportThenLoadGivesTheSameSceneAsGlbAndGltf) {
    const Scene in = roundTripScene();
    for (const char* name : {"scene.glb", "scene.gltf"}) {
        SCOPED_TRACE(name);
        ASSERT_TRUE(exportGltf(in, path(name)));
        GltfLoadReport report;
        cf::Result<Scene> out = loadGltf(path(name), report);
        ASSERT_TRUE(out) << out.error().message();
        EXPECT_EQ(out->source, path(name));
        expectSameScene(in, *out);
        EXPECT_TRUE(report.notes.empty()) << report.notes.front();  // the export uses nothing the loader drops
        EXPECT_EQ(report.normalsComputed + report.tangentsComputed, 0u);
    }
    // .glb is one binary buffer; .gltf embeds it, so each export is exactly one file.
    std::ifstream glb(path("scene.glb"), std::ios::binary);
    char magic[4] = {};
    glb.read(magic, 4);
    EXPECT_EQ(std::string(magic, 4), "glTF");
    const json text = json::parse(std::ifstream(path("scene.gltf")));
    EXPECT_EQ(text["buffers"].size(), 1u);
    EXPECT_EQ(text["buffers"][0]["uri"].get<std::string>().rfind("data:application/octet-stream;base64,", 0), 0u);
    EXPECT_EQ(text["extensions"]["KHR_lights_punctual"]["lights"][2]["extras"]["cellframe_type"], "frankenstein");
    EXPECT_EQ(std::distance(fs::directory_iterator(m_dir), fs::directory_iterator()), 3);  // tri.bin + the two exports
}

TEST_F(GltfFiles, ExportErrors) {
    const Scene s = roundTripScene();
    cf::Status ext = exportGltf(s, path("scene.obj"));
    ASSERT_FALSE(ext);
    EXPECT_EQ(ext.error().code, ExitCode::kUsage);
    cf::Status dir = exportGltf(s, path("no-such-dir/scene.glb"));
    ASSERT_FALSE(dir);
    EXPECT_EQ(dir.error().where, path("no-such-dir/scene.glb"));
    Scene broken = s;
    broken.meshes[1].indices[2] = 3;
    cf::Status idx = exportGltf(broken, path("broken.glb"));
    ASSERT_FALSE(idx);
    EXPECT_TRUE(contains(idx.error().why, "index 3 >= vertex count 3")) << idx.error().why;
    EXPECT_FALSE(fs::exists(path("broken.glb")));
}

TEST(GltfMapping, RoughnessAndMetallicMapOntoKillzoneTerms) {
    EXPECT_FLOAT_EQ(specPowerFromRoughness(1.0f), 1.0f);     // 2/1 − 2 = 0, clamped to 1
    EXPECT_FLOAT_EQ(specPowerFromRoughness(0.5f), 30.0f);    // α = 0.25: 2/0.0625 − 2
    EXPECT_FLOAT_EQ(specPowerFromRoughness(0.0f), 2048.0f);  // a mirror, clamped
    for (float p : {1.0f, 8.0f, 30.0f, 64.0f, 500.0f, 2048.0f})
        EXPECT_NEAR(specPowerFromRoughness(roughnessFromSpecPower(p)), p, p * 1e-4f) << p;
    EXPECT_FLOAT_EQ(specIntensityFromMetallic(0.0f), 0.04f);
    EXPECT_FLOAT_EQ(specIntensityFromMetallic(1.0f), 1.0f);
    for (float s : {0.04f, 0.2f, 0.5f, 1.0f}) EXPECT_NEAR(specIntensityFromMetallic(metallicFromSpecIntensity(s)), s, 1e-6f);
    EXPECT_FLOAT_EQ(rangeFromIntensity(1.0f), 10.0f);
}

// ---- hostile bytes ---------------------------------------------------------------------------

// Mutated GLBs and glTF JSON: every load ends in a scene or a kBadInput error, never a crash
// (this test is in the ASan/UBSan run).
TEST_F(GltfFiles, MutatedFilesNeverCrash) {
    ASSERT_TRUE(exportGltf(roundTripScene(), path("seed.glb")));
    std::ifstream f(path("seed.glb"), std::ios::binary);
    const std::string seed{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
    std::mt19937 rng(1234);
    size_t loaded = 0, rejected = 0;
    auto check = [&](const std::string& bytes, const char* name) {
        cf::Result<Scene> r = loadGltf(write(name, bytes));
        if (r.ok()) {
            ++loaded;
            for (const Mesh& m : r->meshes) {
                for (uint32_t i : m.indices) {
                    ASSERT_LT(i, m.positions.size());
                }
            }
        } else {
            ++rejected;
            ASSERT_EQ(r.error().code, ExitCode::kBadInput) << r.error().message();
            ASSERT_FALSE(r.error().why.empty());
        }
    };
    for (int i = 0; i < 300; ++i) {
        std::string bytes = seed;
        const int flips = 1 + static_cast<int>(rng() % 4);
        for (int k = 0; k < flips; ++k) bytes[rng() % bytes.size()] = static_cast<char>(rng());
        check(bytes, "mutated.glb");
    }
    for (size_t cut : {size_t{0}, size_t{3}, size_t{12}, size_t{19}, size_t{20}, size_t{100}, seed.size() / 2, seed.size() - 1})
        check(seed.substr(0, cut), "truncated.glb");
    // JSON-level: digits and brackets of the text form changed one at a time.
    ASSERT_TRUE(exportGltf(roundTripScene(), path("seed.gltf")));
    std::ifstream g(path("seed.gltf"));
    const std::string text{std::istreambuf_iterator<char>(g), std::istreambuf_iterator<char>()};
    const size_t dataUri = text.find("data:");
    const char replacements[] = "09-.e\"[]{}:,7 ";
    for (int i = 0; i < 300; ++i) {
        std::string bytes = text;
        size_t at = rng() % bytes.size();
        if (at >= dataUri && at < dataUri + 4000) at = rng() % dataUri;  // mostly structure, not base64
        bytes[at] = replacements[rng() % (sizeof replacements - 1)];
        check(bytes, "mutated.gltf");
    }
    EXPECT_GT(rejected, 100u);
    EXPECT_GT(loaded, 0u);
}

}  // namespace
}  // namespace cf::render
