// Stage 3 of the glTF loader, the scene's frame (gltf_scene.h): the default scene's roots, the
// node graph walked depth first, each node's local transform, the scene's cellframe extras, and
// the nodes' cameras and KHR_lights_punctual lights. Trusts stage 2 (gltf_schema.cpp) for every
// index reference (children, camera, mesh, light) and for the properties' types; proves here
// what the schema cannot: at most one parent per node, no cycle, roots that are roots, finite
// transforms, non-zero scales under cameras and lights.
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "gltf_scene.h"

namespace cf::render::gltf {

cf::Result<Scene> SceneBuilder::build() {
    if (cf::Status s = checkNodeGraph(); !s) return s.error();
    std::vector<int> roots;
    std::string rootsPath;
    if (!m_model.scenes.empty()) {
        const size_t scene = m_model.defaultScene >= 0 ? static_cast<size_t>(m_model.defaultScene) : 0;
        roots = m_model.scenes[scene].nodes;
        rootsPath = at("scenes", scene) + ".nodes";
        for (size_t i = 0; i < roots.size(); ++i) {
            if (std::find(roots.begin(), roots.begin() + static_cast<std::ptrdiff_t>(i), roots[i]) != roots.begin() + static_cast<std::ptrdiff_t>(i))
                return error(at(rootsPath, i), "node " + std::to_string(roots[i]) + " is listed twice");
            if (m_parent[static_cast<size_t>(roots[i])] >= 0)
                return error(at(rootsPath, i), "node " + std::to_string(roots[i]) + " is not a root node (it is a child of node " +
                                                   std::to_string(m_parent[static_cast<size_t>(roots[i])]) + ")");
        }
        readSceneExtras(m_model.scenes[scene].extras);
    } else {
        for (size_t i = 0; i < m_model.nodes.size(); ++i)
            if (m_parent[i] < 0) roots.push_back(static_cast<int>(i));
    }
    if (!m_model.animations.empty()) note("animations are ignored (the scene is loaded at rest)");
    if (!m_model.skins.empty()) note("skins are ignored (skinned meshes are drawn in their bind pose)");

    // Depth-first with an explicit stack: a deep hierarchy must not overflow the call stack.
    std::vector<std::pair<int, glm::mat4>> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, glm::mat4(1.0f));
    while (!stack.empty()) {
        const auto [nodeIndex, parentWorld] = stack.back();
        stack.pop_back();
        const tinygltf::Node& node = m_model.nodes[static_cast<size_t>(nodeIndex)];
        const std::string path = at("nodes", static_cast<size_t>(nodeIndex));
        cf::Result<glm::mat4> local = localTransform(node, path);
        if (!local) return local.error();
        const glm::mat4 world = parentWorld * *local;
        if (node.mesh >= 0)
            if (cf::Status s = addMeshInstance(node, nodeIndex, world); !s) return s.error();
        if (node.camera >= 0)
            if (cf::Status s = addCamera(node, world, path); !s) return s.error();
        if (cf::Status s = addLight(node, world, path); !s) return s.error();
        for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.emplace_back(*it, world);
    }
    return std::move(m_scene);
}

// Charges `elements` decoded vertices/indices to the scene's budget.
cf::Status SceneBuilder::spend(uint64_t elements, const std::string& path) {
    m_elements += elements;
    if (m_elements > kMaxSceneElements)
        return error(path, "the scene decodes to more than " + std::to_string(kMaxSceneElements) +
                               " vertices and indices (the loader's limit)", "unsupported glTF");
    return {};
}

// Every node has at most one parent and the hierarchy has no cycle (spec 3.5.1).
cf::Status SceneBuilder::checkNodeGraph() {
    const size_t n = m_model.nodes.size();
    m_parent.assign(n, -1);
    for (size_t i = 0; i < n; ++i) {
        const std::vector<int>& children = m_model.nodes[i].children;
        for (size_t c = 0; c < children.size(); ++c) {
            const auto child = static_cast<size_t>(children[c]);
            if (child == i) return error(at(at("nodes", i) + ".children", c), "node " + std::to_string(i) + " is its own child");
            if (m_parent[child] >= 0)
                return error(at(at("nodes", i) + ".children", c),
                             "node " + std::to_string(child) + " already has parent node " +
                                 std::to_string(m_parent[child]) + " (a node has at most one parent)");
            m_parent[child] = static_cast<int>(i);
        }
    }
    // With one parent each, a cycle is a parent chain that never reaches a root.
    std::vector<uint8_t> state(n, 0);  // 0 unknown, 1 on the current chain, 2 reaches a root
    for (size_t start = 0; start < n; ++start) {
        std::vector<size_t> chain;
        size_t i = start;
        while (state[i] == 0 && m_parent[i] >= 0) {
            state[i] = 1;
            chain.push_back(i);
            i = static_cast<size_t>(m_parent[i]);
        }
        if (state[i] == 1) {
            const auto parent = static_cast<size_t>(m_parent[i]);
            const std::vector<int>& siblings = m_model.nodes[parent].children;
            const size_t c = static_cast<size_t>(std::find(siblings.begin(), siblings.end(), static_cast<int>(i)) - siblings.begin());
            return error(at(at("nodes", parent) + ".children", c),
                         "node " + std::to_string(i) + " is its own ancestor: the node hierarchy has a cycle");
        }
        for (size_t k : chain) state[k] = 2;
        state[i] = 2;
    }
    return {};
}

cf::Result<glm::mat4> SceneBuilder::localTransform(const tinygltf::Node& node, const std::string& path) {
    if (node.matrix.size() == 16) {
        glm::mat4 m;
        for (int i = 0; i < 16; ++i) glm::value_ptr(m)[i] = static_cast<float>(node.matrix[static_cast<size_t>(i)]);
        for (int i = 0; i < 16; ++i)
            if (!std::isfinite(glm::value_ptr(m)[i])) return error(dot(path, "matrix"), "element " + std::to_string(i) + " is not finite as a float");
        return m;
    }
    glm::mat4 m(1.0f);
    if (node.translation.size() == 3)
        m = glm::translate(m, glm::vec3(node.translation[0], node.translation[1], node.translation[2]));
    if (node.rotation.size() == 4) {
        glm::quat q(static_cast<float>(node.rotation[3]), static_cast<float>(node.rotation[0]),
                    static_cast<float>(node.rotation[1]), static_cast<float>(node.rotation[2]));
        const float len = glm::length(q);
        if (!(len > 1e-6f)) return error(dot(path, "rotation"), "the quaternion has zero length");
        m = m * glm::mat4_cast(q / len);
    }
    if (node.scale.size() == 3) m = glm::scale(m, glm::vec3(node.scale[0], node.scale[1], node.scale[2]));
    for (int i = 0; i < 16; ++i)
        if (!std::isfinite(glm::value_ptr(m)[i])) return error(path, "the transform is not finite as floats");
    return m;
}

void SceneBuilder::readSceneExtras(const tinygltf::Value& extras) {
    auto color = [&](const char* key, glm::vec3& out) {
        if (!extras.Has(key)) return;
        const tinygltf::Value& v = extras.Get(key);
        if (!v.IsArray() || v.ArrayLen() != 3) return;
        glm::vec3 c;
        for (int i = 0; i < 3; ++i) {
            if (!v.Get(i).IsNumber() || !std::isfinite(v.Get(i).GetNumberAsDouble())) return;
            c[i] = static_cast<float>(v.Get(i).GetNumberAsDouble());
        }
        out = c;
    };
    color("cellframe_sky_color", m_scene.skyColor);
    color("cellframe_ground_color", m_scene.groundColor);
    color("cellframe_ambient", m_scene.ambient);
}

cf::Status SceneBuilder::addCamera(const tinygltf::Node& node, const glm::mat4& world, const std::string& path) {
    const auto ci = static_cast<size_t>(node.camera);
    const tinygltf::Camera& g = m_model.cameras[ci];
    Camera c;
    c.name = !g.name.empty() ? g.name : !node.name.empty() ? node.name : "camera" + std::to_string(m_scene.cameras.size());
    // A camera's view ignores its node's scale: keep the rotation and the position.
    c.world = world;
    for (int axis = 0; axis < 3; ++axis) {
        const float len = glm::length(glm::vec3(world[axis]));
        if (!(len > 1e-12f)) return error(path, "the camera's node has a zero scale");
        c.world[axis] = glm::vec4(glm::vec3(world[axis]) / len, 0.0f);
    }
    if (g.type == "perspective") {
        c.perspective = true;
        c.yfov = static_cast<float>(g.perspective.yfov);
        c.aspect = static_cast<float>(g.perspective.aspectRatio);
        c.znear = static_cast<float>(g.perspective.znear);
        c.zfar = static_cast<float>(g.perspective.zfar);
    } else {
        c.perspective = false;
        c.xmag = static_cast<float>(g.orthographic.xmag);
        c.ymag = static_cast<float>(g.orthographic.ymag);
        c.znear = static_cast<float>(g.orthographic.znear);
        c.zfar = static_cast<float>(g.orthographic.zfar);
    }
    m_scene.cameras.push_back(std::move(c));
    return {};
}

cf::Status SceneBuilder::addLight(const tinygltf::Node& node, const glm::mat4& world, const std::string& path) {
    const auto ext = node.extensions.find("KHR_lights_punctual");
    if (ext == node.extensions.end() || !ext->second.Has("light")) return {};
    const auto li = static_cast<size_t>(ext->second.Get("light").GetNumberAsInt());
    const tinygltf::Light& g = m_model.lights[li];
    const glm::vec3 color = g.color.size() == 3 ? glm::vec3(g.color[0], g.color[1], g.color[2]) : glm::vec3(1.0f);
    const float intensity = static_cast<float>(g.intensity) * kGltfLightScale;
    const glm::vec3 minusZ = glm::vec3(world * glm::vec4(0, 0, -1, 0));
    if (!(glm::length(minusZ) > 1e-12f)) return error(path, "the light's node has a zero scale");
    const glm::vec3 forward = glm::normalize(minusZ);
    if (g.type == "directional") {
        if (m_haveSun) {
            note(path + ": only the first directional light is used (as the sun)");
            return {};
        }
        m_haveSun = true;
        m_scene.sun.direction = -forward;  // towards the light: the node's +Z
        m_scene.sun.color = color;
        m_scene.sun.intensity = intensity;
        return {};
    }
    Light l;
    l.name = !g.name.empty() ? g.name : !node.name.empty() ? node.name : at("lights", li);
    l.position = glm::vec3(world[3]);
    l.direction = forward;
    l.color = color;
    l.intensity = intensity;
    l.range = g.range > 0 ? static_cast<float>(g.range) : rangeFromIntensity(intensity);
    if (g.type == "spot") {
        l.type = LightType::kSpot;
        l.innerCone = static_cast<float>(g.spot.innerConeAngle);
        l.outerCone = static_cast<float>(g.spot.outerConeAngle);
        if (g.extras.Has("cellframe_type") && g.extras.Get("cellframe_type").IsString() &&
            g.extras.Get("cellframe_type").Get<std::string>() == "frankenstein")
            l.type = LightType::kFrankenstein;
    } else {
        l.type = LightType::kPoint;
    }
    if (g.extras.Has("cellframe_casts_shadows") && g.extras.Get("cellframe_casts_shadows").IsBool())
        l.castsShadows = g.extras.Get("cellframe_casts_shadows").Get<bool>();
    m_scene.lights.push_back(std::move(l));
    return {};
}

}  // namespace cf::render::gltf
