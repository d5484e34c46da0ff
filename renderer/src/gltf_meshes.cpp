// Stage 3 of the glTF loader, meshes (gltf_scene.h): each primitive a node draws becomes one
// scene mesh, decoded once however many nodes use it. Trusts stage 2 (gltf_schema.cpp) for the
// attribute and index accessor references and the primitive mode's range, and the accessor
// views (gltf_accessors.cpp) for byte ranges; proves here each attribute's format and that its
// count matches POSITION's, every index below the vertex count, every value finite, and the
// scene's element budget. Repairs what the spec lets a reader repair: flat normals without
// NORMAL, zero normals, strips and fans as lists, tangents (tangents.h) for normal-mapped
// primitives without TANGENT.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "gltf_scene.h"
#include "tangents.h"

namespace cf::render::gltf {
namespace {

const Format kPositionFormat{3, {TINYGLTF_COMPONENT_TYPE_FLOAT}, true};
const Format kNormalFormat{3, {TINYGLTF_COMPONENT_TYPE_FLOAT}, true};
const Format kTangentFormat{4, {TINYGLTF_COMPONENT_TYPE_FLOAT}, true};
const Format kTexcoordFormat{
    2, {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT}, true};
const Format kIndexFormat{
    1,
    {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT},
    false};

glm::vec3 anyPerpendicular(const glm::vec3& n) {
    const glm::vec3 axis = std::fabs(n.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
    return glm::normalize(glm::cross(axis, n));
}

}  // namespace

cf::Status SceneBuilder::addMeshInstance(const tinygltf::Node& node, int nodeIndex, const glm::mat4& world) {
    const auto mi = static_cast<size_t>(node.mesh);
    const tinygltf::Mesh& mesh = m_model.meshes[mi];
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
        cf::Result<int> sceneMesh = meshFor(mi, p);
        if (!sceneMesh) return sceneMesh.error();
        if (*sceneMesh < 0) continue;  // nothing drawable
        Object o;
        o.name = node.name.empty() ? at("nodes", static_cast<size_t>(nodeIndex)) : node.name;
        if (mesh.primitives.size() > 1) o.name += "#" + std::to_string(p);
        o.mesh = *sceneMesh;
        o.world = world;
        // A transparent surface casts no shadow (neither in the bake nor in the shadow maps): its
        // coverage is not all or nothing.
        o.castsShadows = !m_scene.materials[static_cast<size_t>(m_scene.meshes[static_cast<size_t>(o.mesh)].material)].blend;
        m_scene.objects.push_back(std::move(o));
    }
    return {};
}

// The scene mesh of primitive p of mesh mi (decoded once however many nodes use it); -1 for
// a primitive that draws no triangles.
cf::Result<int> SceneBuilder::meshFor(size_t mi, size_t p) {
    const auto key = std::make_pair(mi, p);
    if (auto it = m_meshes.find(key); it != m_meshes.end()) return it->second;
    cf::Result<int> r = decodePrimitive(mi, p);
    if (r) m_meshes[key] = *r;
    return r;
}

cf::Result<int> SceneBuilder::decodePrimitive(size_t mi, size_t p) {
    const tinygltf::Primitive& prim = m_model.meshes[mi].primitives[p];
    const std::string path = at(at("meshes", mi) + ".primitives", p);
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
        ++m_report.primitivesSkipped;
        note(path + ": points and lines are not drawn (skipped)");
        return -1;
    }
    if (!prim.targets.empty()) note(path + ": morph targets are ignored");
    for (const auto& [name, index] : prim.attributes)
        if (name.rfind("COLOR_", 0) == 0 || name.rfind("JOINTS_", 0) == 0 || name.rfind("WEIGHTS_", 0) == 0)
            note(path + ": attribute " + name + " is ignored");

    Mesh mesh;
    mesh.name = m_model.meshes[mi].name.empty() ? at("meshes", mi) : m_model.meshes[mi].name;
    if (m_model.meshes[mi].primitives.size() > 1) mesh.name += "#" + std::to_string(p);
    const std::string attrs = dot(path, "attributes");
    auto attribute = [&](const char* name) -> int {
        const auto it = prim.attributes.find(name);
        return it == prim.attributes.end() ? -1 : it->second;
    };
    const int position = attribute("POSITION");
    if (position < 0) return error(dot(attrs, "POSITION"), "required attribute is missing");
    // Reads attribute `name` into `out`, checking its format and that its count matches POSITION's.
    auto read = [&](const char* name, const Format& format, auto& out) -> cf::Status {
        const int index = attribute(name);
        if (index < 0) return {};
        const std::string field = dot(attrs, name);
        cf::Result<AccessorView> v = accessorView(index, field, format);
        if (!v) return v.error();
        if (!mesh.positions.empty() && v->count != mesh.positions.size())
            return error(field, "count " + std::to_string(v->count) + " != POSITION count " + std::to_string(mesh.positions.size()));
        if (cf::Status s = spend(v->count, field); !s) return s;
        return readVectors(*v, field, out);
    };
    if (cf::Status s = read("POSITION", kPositionFormat, mesh.positions); !s) return s.error();
    if (cf::Status s = read("NORMAL", kNormalFormat, mesh.normals); !s) return s.error();
    if (cf::Status s = read("TEXCOORD_0", kTexcoordFormat, mesh.uvs); !s) return s.error();
    if (cf::Status s = read("TANGENT", kTangentFormat, mesh.tangents); !s) return s.error();
    const size_t vertexCount = mesh.positions.size();

    std::vector<uint32_t> indices;
    if (prim.indices >= 0) {
        const std::string field = dot(path, "indices");
        cf::Result<AccessorView> v = accessorView(prim.indices, field, kIndexFormat);
        if (!v) return v.error();
        if (cf::Status s = spend(v->count, field); !s) return s.error();
        indices.resize(v->count);
        for (size_t i = 0; i < v->count; ++i) {
            indices[i] = v->index(i);
            if (indices[i] >= vertexCount)
                return error(field, "indices[" + std::to_string(i) + "] = " + std::to_string(indices[i]) +
                                        " >= vertex count " + std::to_string(vertexCount));
        }
    } else {
        indices.resize(vertexCount);
        for (size_t i = 0; i < vertexCount; ++i) indices[i] = static_cast<uint32_t>(i);
    }
    mesh.indices = toTriangleList(indices, mode, path);
    // Flat normals give every index its own vertex (position, normal, uv, tangent).
    if (mesh.normals.empty())
        if (cf::Status s = spend(mesh.indices.size() * 4, path); !s) return s.error();
    if (mesh.indices.empty()) {
        note(path + ": no triangles (skipped)");
        return -1;
    }

    cf::Result<int> material = materialFor(prim.material);
    if (!material) return material.error();
    mesh.material = *material;
    const bool normalMapped = m_scene.materials[static_cast<size_t>(*material)].normalTexture >= 0;

    if (mesh.normals.empty()) {
        // The spec: without NORMAL, clients must compute flat normals.
        flatten(mesh);
        ++m_report.normalsComputed;
    } else {
        repairNormals(mesh, path);
    }
    if (!mesh.tangents.empty()) {
        for (size_t i = 0; i < mesh.tangents.size(); ++i) {
            glm::vec3 t(mesh.tangents[i]);
            const float len = glm::length(t);
            t = len > 1e-12f ? t / len : anyPerpendicular(mesh.normals[i]);
            mesh.tangents[i] = glm::vec4(t, mesh.tangents[i].w < 0.0f ? -1.0f : 1.0f);
        }
    } else if (normalMapped) {
        if (mesh.uvs.empty()) note(path + ": normal-mapped without TEXCOORD_0 (tangents are arbitrary)");
        computeTangents(mesh);
        ++m_report.tangentsComputed;
    }
    mesh.computeBounds();
    m_scene.meshes.push_back(std::move(mesh));
    return static_cast<int>(m_scene.meshes.size() - 1);
}

std::vector<uint32_t> SceneBuilder::toTriangleList(const std::vector<uint32_t>& in, int mode, const std::string& path) {
    std::vector<uint32_t> out;
    if (mode == TINYGLTF_MODE_TRIANGLES) {
        out.assign(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(in.size() / 3 * 3));
        if (in.size() % 3 != 0)
            note(path + ": " + std::to_string(in.size()) + " vertices is not a multiple of 3 (the last " +
                 std::to_string(in.size() % 3) + " dropped)");
        return out;
    }
    ++m_report.stripsConverted;
    for (size_t i = 0; i + 2 < in.size(); ++i) {
        uint32_t a, b, c;
        if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
            // Spec 3.7.2.1: triangle i is (p_i, p_{i+1+i%2}, p_{i+2-i%2}), keeping one winding.
            a = in[i], b = in[i + 1 + i % 2], c = in[i + 2 - i % 2];
        } else {
            a = in[i + 1], b = in[i + 2], c = in[0];
        }
        if (a == b || b == c || a == c) continue;  // strips stitch with degenerate triangles
        out.insert(out.end(), {a, b, c});
    }
    return out;
}

// Gives every triangle its own three vertices and their face normal.
void SceneBuilder::flatten(Mesh& mesh) {
    Mesh flat;
    const size_t n = mesh.indices.size();
    flat.positions.reserve(n);
    for (size_t i = 0; i < n; ++i) {
        const uint32_t v = mesh.indices[i];
        flat.positions.push_back(mesh.positions[v]);
        if (!mesh.uvs.empty()) flat.uvs.push_back(mesh.uvs[v]);
        if (!mesh.tangents.empty()) flat.tangents.push_back(mesh.tangents[v]);
        flat.indices.push_back(static_cast<uint32_t>(i));
    }
    flat.normals.resize(n);
    for (size_t t = 0; t + 2 < n; t += 3) {
        const glm::vec3 c = glm::cross(flat.positions[t + 1] - flat.positions[t], flat.positions[t + 2] - flat.positions[t]);
        const float len = glm::length(c);
        const glm::vec3 normal = len > 0.0f && std::isfinite(len) ? c / len : glm::vec3(0, 1, 0);
        flat.normals[t] = flat.normals[t + 1] = flat.normals[t + 2] = normal;
    }
    mesh.positions = std::move(flat.positions);
    mesh.normals = std::move(flat.normals);
    mesh.uvs = std::move(flat.uvs);
    mesh.tangents = std::move(flat.tangents);
    mesh.indices = std::move(flat.indices);
}

// Normals must be unit length; zero ones take the area-weighted normal of their triangles.
void SceneBuilder::repairNormals(Mesh& mesh, const std::string& path) {
    std::vector<size_t> zero;
    for (size_t i = 0; i < mesh.normals.size(); ++i) {
        const float len = glm::length(mesh.normals[i]);
        if (len > 1e-12f) mesh.normals[i] /= len;
        else zero.push_back(i);
    }
    if (zero.empty()) return;
    note(path + ": " + plural(zero.size(), "zero-length normal") + " replaced by face normals");
    std::vector<glm::vec3> smooth(mesh.positions.size(), glm::vec3(0.0f));
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
        const glm::vec3 n = glm::cross(mesh.positions[b] - mesh.positions[a], mesh.positions[c] - mesh.positions[a]);
        smooth[a] += n, smooth[b] += n, smooth[c] += n;
    }
    for (size_t i : zero) {
        const float len = glm::length(smooth[i]);
        mesh.normals[i] = len > 0.0f && std::isfinite(len) ? smooth[i] / len : glm::vec3(0, 1, 0);
    }
}

}  // namespace cf::render::gltf
