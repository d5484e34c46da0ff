// Stage 3 of the glTF loader (gltf_loader.cpp): tinygltf's model → Scene. SceneBuilder trusts
// what stage 2 (gltf_schema.cpp) proved of the JSON and what loadGltf checked after tinygltf: the
// same arrays, every index reference in range, every property of its schema type. It trusts
// nothing about the data those references reach: accessor byte ranges, index values, NaN/Inf,
// the node graph's shape and image contents are checked as the data is read. Its members are
// defined by topic:
//
//   gltf_scene.cpp      the node graph, transforms, scene extras, cameras and lights
//   gltf_accessors.cpp  accessor views into buffers (stride, alignment, byte ranges)
//   gltf_meshes.cpp     primitives → meshes: attributes, indices, strips and fans, normals, tangents
//   gltf_materials.cpp  metallic-roughness → the G-buffer's terms, textures decoded on use
//
// Every failure is a cf::Error{what, "<file>: <field path>", why}.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "gltf_internal.h"
#include "renderer/gltf.h"

namespace cf::render::gltf {

// A view of an accessor's elements inside its buffer; bytes == nullptr means all zeros (an
// accessor without a bufferView).
struct AccessorView {
    const uint8_t* bytes = nullptr;
    size_t stride = 0, count = 0;
    int componentType = 0, components = 0;
    bool normalized = false;

    float component(size_t element, int c) const {
        if (!bytes) return 0.0f;
        const uint8_t* p = bytes + element * stride + static_cast<size_t>(c) * componentSize(componentType);
        switch (componentType) {
            case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? *p / 255.0f : *p;
            case TINYGLTF_COMPONENT_TYPE_BYTE: {
                const auto v = static_cast<int8_t>(*p);
                return normalized ? std::max(v / 127.0f, -1.0f) : v;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                uint16_t v; std::memcpy(&v, p, 2);
                return normalized ? v / 65535.0f : v;
            }
            case TINYGLTF_COMPONENT_TYPE_SHORT: {
                int16_t v; std::memcpy(&v, p, 2);
                return normalized ? std::max(v / 32767.0f, -1.0f) : v;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
                uint32_t v; std::memcpy(&v, p, 4);
                return static_cast<float>(v);
            }
            default: return 0.0f;
        }
    }
    uint32_t index(size_t element) const {
        if (!bytes) return 0;
        const uint8_t* p = bytes + element * stride;
        switch (componentType) {
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return *p;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, p, 2); return v; }
            default: { uint32_t v; std::memcpy(&v, p, 4); return v; }
        }
    }
};

// The formats glTF 2.0 allows for an attribute (spec 3.7.2.1) or for indices.
struct Format {
    int components;
    std::vector<int> componentTypes;
    bool integersNormalized;  // integer component types must be normalized (texcoords) or not (indices)
};

class SceneBuilder {
public:
    SceneBuilder(std::string file, const tinygltf::Model& model, GltfLoadReport& report)
        : m_file(std::move(file)), m_model(model), m_report(report) {}

    cf::Result<Scene> build();

private:
    cf::Error error(const std::string& where, const std::string& why, const char* what = "invalid glTF") const {
        return cf::Error{what, m_file + ": " + where, why};
    }
    void note(const std::string& text) {
        if (m_report.notes.size() > kMaxNotes) return;
        if (m_report.notes.size() == kMaxNotes) {
            m_report.notes.push_back("(further notes left out)");
            return;
        }
        if (std::find(m_report.notes.begin(), m_report.notes.end(), text) == m_report.notes.end())
            m_report.notes.push_back(text);
    }

    cf::Status spend(uint64_t elements, const std::string& path);
    cf::Status checkNodeGraph();
    cf::Result<glm::mat4> localTransform(const tinygltf::Node& node, const std::string& path);
    void readSceneExtras(const tinygltf::Value& extras);

    // ---- accessors (gltf_accessors.cpp) ----

    cf::Result<AccessorView> accessorView(int accessorIndex, const std::string& usedBy, const Format& format);

    template <int N>
    cf::Status readVectors(const AccessorView& v, const std::string& field, std::vector<glm::vec<N, float>>& out) {
        out.resize(v.count);
        for (size_t e = 0; e < v.count; ++e)
            for (int c = 0; c < N; ++c) {
                const float f = v.component(e, c);
                if (!std::isfinite(f))
                    return error(field, "element " + std::to_string(e) + " component " + std::to_string(c) + " is " +
                                            formatNumber(f) + " (positions, normals, tangents and texcoords must be finite)");
                out[e][c] = f;
            }
        return {};
    }

    // ---- meshes (gltf_meshes.cpp) ----

    cf::Status addMeshInstance(const tinygltf::Node& node, int nodeIndex, const glm::mat4& world);
    cf::Result<int> meshFor(size_t mi, size_t p);
    cf::Result<int> decodePrimitive(size_t mi, size_t p);
    std::vector<uint32_t> toTriangleList(const std::vector<uint32_t>& in, int mode, const std::string& path);
    static void flatten(Mesh& mesh);
    void repairNormals(Mesh& mesh, const std::string& path);

    // ---- materials and textures (gltf_materials.cpp) ----

    cf::Result<int> materialFor(int gltfMaterial);
    cf::Status convertMaterial(size_t mi, Material& m);
    static glm::vec3 meanLinearColor(const Texture& t);
    cf::Result<int> textureFor(const tinygltf::TextureInfo& info, bool srgb, const std::string& field);

    // ---- cameras and lights (gltf_scene.cpp) ----

    cf::Status addCamera(const tinygltf::Node& node, const glm::mat4& world, const std::string& path);
    cf::Status addLight(const tinygltf::Node& node, const glm::mat4& world, const std::string& path);


    std::string m_file;
    const tinygltf::Model& m_model;
    GltfLoadReport& m_report;
    Scene m_scene;
    std::vector<int> m_parent;
    std::map<std::pair<size_t, size_t>, int> m_meshes;    // (mesh, primitive) → scene mesh or -1
    std::map<int, int> m_materials;                       // glTF material (-1 default) → scene material
    std::map<std::pair<size_t, bool>, int> m_textures;    // (glTF image, srgb) → scene texture
    bool m_haveSun = false;
    uint64_t m_elements = 0;
    uint64_t m_texels = 0;
};

}  // namespace cf::render::gltf
