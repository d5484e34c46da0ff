// Scene → glTF 2.0: the inverse of gltf_loader.cpp's mapping (docs/GLTF.md "Export").
//
// The JSON is built with nlohmann::json and every array goes into one binary buffer: the GLB's
// BIN chunk, or for .gltf the same bytes as a base64 data URI, so an export is always a single
// file that can be written atomically.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>
#include <stb/stb_image_write.h>

#include "renderer/gltf.h"
#include "renderer/image_io.h"

namespace cf::render {
namespace {

using json = nlohmann::json;

constexpr int kFloat = 5126;
constexpr int kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;

std::string base64(const std::vector<uint8_t>& bytes) {
    static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const uint32_t n = uint32_t{bytes[i]} << 16 | (i + 1 < bytes.size() ? uint32_t{bytes[i + 1]} << 8 : 0) |
                           (i + 2 < bytes.size() ? uint32_t{bytes[i + 2]} : 0);
        out += kAlphabet[(n >> 18) & 63];
        out += kAlphabet[(n >> 12) & 63];
        out += i + 1 < bytes.size() ? kAlphabet[(n >> 6) & 63] : '=';
        out += i + 2 < bytes.size() ? kAlphabet[n & 63] : '=';
    }
    return out;
}

json vec(const glm::vec3& v) { return json::array({v.x, v.y, v.z}); }

bool finite(const float* p, size_t n) {
    return std::all_of(p, p + n, [](float f) { return std::isfinite(f); });
}

// The single binary buffer and the bufferViews/accessors that slice it.
class BufferBuilder {
public:
    size_t addView(const void* data, size_t bytes, int target) {
        while (m_bin.size() % 4 != 0) m_bin.push_back(0);  // every component type aligned
        json view = {{"buffer", 0}, {"byteOffset", m_bin.size()}, {"byteLength", bytes}};
        if (target) view["target"] = target;
        const auto* p = static_cast<const uint8_t*>(data);
        m_bin.insert(m_bin.end(), p, p + bytes);
        m_views.push_back(std::move(view));
        return m_views.size() - 1;
    }

    template <int N>
    size_t addVectors(const std::vector<glm::vec<N, float>>& v, bool withBounds) {
        const size_t view = addView(v.data(), v.size() * sizeof(v[0]), kArrayBuffer);
        json acc = {{"bufferView", view}, {"componentType", kFloat}, {"count", v.size()},
                    {"type", "VEC" + std::to_string(N)}};
        if (withBounds) {
            // POSITION requires min and max (spec 3.7.2.1).
            glm::vec<N, float> lo = v[0], hi = v[0];
            for (const auto& e : v) lo = glm::min(lo, e), hi = glm::max(hi, e);
            acc["min"] = json::array();
            acc["max"] = json::array();
            for (int i = 0; i < N; ++i) acc["min"].push_back(lo[i]), acc["max"].push_back(hi[i]);
        }
        m_accessors.push_back(std::move(acc));
        return m_accessors.size() - 1;
    }

    size_t addIndices(const std::vector<uint32_t>& indices) {
        const size_t view = addView(indices.data(), indices.size() * 4, kElementArrayBuffer);
        m_accessors.push_back({{"bufferView", view}, {"componentType", kUnsignedInt}, {"count", indices.size()}, {"type", "SCALAR"}});
        return m_accessors.size() - 1;
    }

    std::vector<uint8_t>& bin() { return m_bin; }
    json& views() { return m_views; }
    json& accessors() { return m_accessors; }

private:
    std::vector<uint8_t> m_bin;
    json m_views = json::array();
    json m_accessors = json::array();
};

// A node matrix whose −Z is `forward` (glTF lights and cameras look down −Z), at `position`.
glm::mat4 lookAlong(const glm::vec3& position, const glm::vec3& forward) {
    const glm::vec3 f = glm::normalize(forward);
    const glm::vec3 up = std::fabs(f.y) < 0.999f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    const glm::vec3 right = glm::normalize(glm::cross(f, up));
    const glm::vec3 trueUp = glm::cross(right, f);
    glm::mat4 m(1.0f);
    m[0] = glm::vec4(right, 0.0f);
    m[1] = glm::vec4(trueUp, 0.0f);
    m[2] = glm::vec4(-f, 0.0f);
    m[3] = glm::vec4(position, 1.0f);
    return m;
}

json matrixJson(const glm::mat4& m) {
    json a = json::array();
    for (int i = 0; i < 16; ++i) a.push_back(glm::value_ptr(m)[i]);  // column-major, as glTF
    return a;
}

cf::Status encodePng(const Texture& t, std::vector<uint8_t>& png) {
    std::vector<uint8_t> rgba(t.texels.size() * 4);
    for (size_t i = 0; i < t.texels.size(); ++i) {
        const uint32_t x = t.texels[i];
        rgba[i * 4 + 0] = static_cast<uint8_t>(x >> 16);
        rgba[i * 4 + 1] = static_cast<uint8_t>(x >> 8);
        rgba[i * 4 + 2] = static_cast<uint8_t>(x);
        rgba[i * 4 + 3] = static_cast<uint8_t>(x >> 24);
    }
    auto append = [](void* context, void* data, int size) {
        auto* out = static_cast<std::vector<uint8_t>*>(context);
        out->insert(out->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
    };
    if (!stbi_write_png_to_func(append, &png, static_cast<int>(t.width), static_cast<int>(t.height), 4, rgba.data(),
                                static_cast<int>(t.width * 4)))
        return cf::Error{"cannot export glTF", "texture '" + t.name + "'", "PNG encoding failed"};
    return {};
}

class Exporter {
public:
    Exporter(const Scene& scene, std::string path) : m_scene(scene), m_path(std::move(path)) {}

    cf::Result<json> build() {
        m_root["asset"] = {{"version", "2.0"}, {"generator", "cellframe"}};
        if (cf::Status s = textures(); !s) return s.error();
        if (cf::Status s = materials(); !s) return s.error();
        if (cf::Status s = meshes(); !s) return s.error();
        if (cf::Status s = nodes(); !s) return s.error();
        m_root["bufferViews"] = m_buffer.views();
        m_root["accessors"] = m_buffer.accessors();
        m_root["buffers"] = json::array({{{"byteLength", std::max<size_t>(m_buffer.bin().size(), 4)}}});
        while (m_buffer.bin().size() % 4 != 0 || m_buffer.bin().empty()) m_buffer.bin().push_back(0);
        m_root["extensionsUsed"] = json::array({"KHR_lights_punctual"});
        if (m_usesEmissiveStrength) m_root["extensionsUsed"].push_back("KHR_materials_emissive_strength");
        for (const char* key : {"images", "textures", "materials", "meshes", "cameras", "bufferViews", "accessors"})
            if (m_root.contains(key) && m_root[key].empty()) m_root.erase(key);
        return std::move(m_root);
    }

    std::vector<uint8_t>& bin() { return m_buffer.bin(); }

private:
    cf::Error bad(const std::string& field, const std::string& why) const {
        return cf::Error{"cannot export glTF", m_path + ": " + field, why};
    }

    cf::Status textures() {
        m_root["images"] = json::array();
        m_root["textures"] = json::array();
        for (size_t i = 0; i < m_scene.textures.size(); ++i) {
            const Texture& t = m_scene.textures[i];
            if (t.width == 0 || t.height == 0 || t.texels.size() != size_t{t.width} * t.height)
                return bad("textures[" + std::to_string(i) + "]", "texel count does not match its size");
            std::vector<uint8_t> png;
            if (cf::Status s = encodePng(t, png); !s) return s;
            const size_t view = m_buffer.addView(png.data(), png.size(), 0);
            json image = {{"bufferView", view}, {"mimeType", "image/png"}};
            if (!t.name.empty()) image["name"] = t.name;
            m_root["images"].push_back(std::move(image));
            m_root["textures"].push_back({{"source", i}});
        }
        return {};
    }

    json textureRef(int index) const { return {{"index", index}}; }

    cf::Status materials() {
        m_root["materials"] = json::array();
        for (size_t i = 0; i < m_scene.materials.size(); ++i) {
            const Material& m = m_scene.materials[i];
            const std::string field = "materials[" + std::to_string(i) + "]";
            for (int t : {m.albedoTexture, m.normalTexture})
                if (t >= static_cast<int>(m_scene.textures.size())) return bad(field, "texture index " + std::to_string(t) + " out of range");
            const glm::vec3 albedo = glm::clamp(m.albedo, 0.0f, 1.0f);  // glTF's factors are in [0, 1]
            json pbr = {{"baseColorFactor", {albedo.r, albedo.g, albedo.b, std::clamp(m.alpha, 0.0f, 1.0f)}},
                        {"metallicFactor", metallicFromSpecIntensity(m.specIntensity)},
                        {"roughnessFactor", roughnessFromSpecPower(m.specPower)}};
            if (m.albedoTexture >= 0) pbr["baseColorTexture"] = textureRef(m.albedoTexture);
            json out = {{"pbrMetallicRoughness", pbr}};
            if (!m.name.empty()) out["name"] = m.name;
            if (m.normalTexture >= 0) out["normalTexture"] = {{"index", m.normalTexture}, {"scale", m.normalScale}};
            // Emissive radiance above 1 needs KHR_materials_emissive_strength (the factor is [0, 1]).
            const float peak = std::max({m.emissive.r, m.emissive.g, m.emissive.b});
            if (peak > 0.0f) {
                const float strength = std::max(peak, 1.0f);
                out["emissiveFactor"] = vec(glm::max(m.emissive, 0.0f) / strength);
                if (strength > 1.0f) {
                    out["extensions"]["KHR_materials_emissive_strength"] = {{"emissiveStrength", strength}};
                    m_usesEmissiveStrength = true;
                }
            }
            if (m.blend) {
                out["alphaMode"] = "BLEND";
            } else if (m.alphaMask) {
                out["alphaMode"] = "MASK";
                out["alphaCutoff"] = m.alphaCutoff;
            }
            if (m.doubleSided) out["doubleSided"] = true;
            m_root["materials"].push_back(std::move(out));
        }
        return {};
    }

    cf::Status meshes() {
        m_root["meshes"] = json::array();
        m_meshIndex.assign(m_scene.meshes.size(), -1);
        for (size_t i = 0; i < m_scene.meshes.size(); ++i) {
            const Mesh& mesh = m_scene.meshes[i];
            const std::string field = "meshes[" + std::to_string(i) + "]";
            const size_t n = mesh.positions.size();
            if (n == 0 || mesh.indices.empty()) continue;  // glTF accessors hold at least one element
            if ((!mesh.normals.empty() && mesh.normals.size() != n) || (!mesh.uvs.empty() && mesh.uvs.size() != n) ||
                (!mesh.tangents.empty() && mesh.tangents.size() != n))
                return bad(field, "attribute counts differ from the position count " + std::to_string(n));
            if (!finite(&mesh.positions[0].x, n * 3) || (!mesh.normals.empty() && !finite(&mesh.normals[0].x, n * 3)) ||
                (!mesh.uvs.empty() && !finite(&mesh.uvs[0].x, n * 2)) ||
                (!mesh.tangents.empty() && !finite(&mesh.tangents[0].x, n * 4)))
                return bad(field, "a vertex attribute is not finite");
            for (uint32_t index : mesh.indices)
                if (index >= n) return bad(field, "index " + std::to_string(index) + " >= vertex count " + std::to_string(n));
            if (mesh.material < 0 || static_cast<size_t>(mesh.material) >= m_scene.materials.size())
                return bad(field + ".material", "material " + std::to_string(mesh.material) + " does not exist");
            // Without NORMAL the loader computes flat normals, as the spec asks of every reader.
            json attributes = {{"POSITION", m_buffer.addVectors(mesh.positions, true)}};
            if (!mesh.normals.empty()) attributes["NORMAL"] = m_buffer.addVectors(mesh.normals, false);
            if (!mesh.uvs.empty()) attributes["TEXCOORD_0"] = m_buffer.addVectors(mesh.uvs, false);
            if (!mesh.tangents.empty()) attributes["TANGENT"] = m_buffer.addVectors(mesh.tangents, false);
            json primitive = {{"attributes", attributes}, {"indices", m_buffer.addIndices(mesh.indices)},
                              {"material", mesh.material}};
            json out = {{"primitives", json::array({primitive})}};
            if (!mesh.name.empty()) out["name"] = mesh.name;
            m_meshIndex[i] = static_cast<int>(m_root["meshes"].size());
            m_root["meshes"].push_back(std::move(out));
        }
        return {};
    }

    size_t addNode(json node) {
        m_root["nodes"].push_back(std::move(node));
        m_sceneNodes.push_back(m_root["nodes"].size() - 1);
        return m_sceneNodes.back();
    }

    cf::Status nodes() {
        m_root["nodes"] = json::array();
        for (size_t i = 0; i < m_scene.objects.size(); ++i) {
            const Object& o = m_scene.objects[i];
            const std::string field = "objects[" + std::to_string(i) + "]";
            if (o.mesh < 0 || static_cast<size_t>(o.mesh) >= m_scene.meshes.size())
                return bad(field + ".mesh", "mesh " + std::to_string(o.mesh) + " does not exist");
            if (!finite(glm::value_ptr(o.world), 16)) return bad(field + ".world", "the matrix is not finite");
            json node = {{"name", o.name}};
            if (m_meshIndex[static_cast<size_t>(o.mesh)] >= 0) node["mesh"] = m_meshIndex[static_cast<size_t>(o.mesh)];
            if (o.world != glm::mat4(1.0f)) node["matrix"] = matrixJson(o.world);
            addNode(std::move(node));
        }

        m_root["cameras"] = json::array();
        for (size_t i = 0; i < m_scene.cameras.size(); ++i) {
            const Camera& c = m_scene.cameras[i];
            const std::string field = "cameras[" + std::to_string(i) + "]";
            json camera;
            if (c.perspective) {
                if (!(c.yfov > 0.0f && c.yfov < M_PI) || !(c.znear > 0.0f))
                    return bad(field, "a perspective camera needs yfov in (0, π) and znear > 0");
                camera = {{"type", "perspective"}, {"perspective", {{"yfov", c.yfov}, {"znear", c.znear}}}};
                if (c.zfar > c.znear) camera["perspective"]["zfar"] = c.zfar;
                if (c.aspect > 0.0f) camera["perspective"]["aspectRatio"] = c.aspect;
            } else {
                if (!(c.zfar > c.znear) || c.znear < 0.0f || c.xmag == 0.0f || c.ymag == 0.0f)
                    return bad(field, "an orthographic camera needs zfar > znear >= 0 and non-zero xmag, ymag");
                camera = {{"type", "orthographic"},
                          {"orthographic", {{"xmag", c.xmag}, {"ymag", c.ymag}, {"znear", c.znear}, {"zfar", c.zfar}}}};
            }
            if (!c.name.empty()) camera["name"] = c.name;
            m_root["cameras"].push_back(std::move(camera));
            addNode({{"name", c.name}, {"camera", i}, {"matrix", matrixJson(c.world)}});
        }

        json lights = json::array();
        for (size_t i = 0; i < m_scene.lights.size(); ++i) {
            const Light& l = m_scene.lights[i];
            if (!(glm::length(l.direction) > 0.0f)) return bad("lights[" + std::to_string(i) + "]", "direction is zero");
            json light = {{"color", vec(l.color)}, {"intensity", l.intensity / kGltfLightScale}, {"range", l.range}};
            if (!l.name.empty()) light["name"] = l.name;
            if (l.type == LightType::kPoint) {
                light["type"] = "point";
            } else {
                light["type"] = "spot";
                const float outer = std::clamp(l.outerCone, 1e-4f, static_cast<float>(M_PI / 2));
                light["spot"] = {{"innerConeAngle", std::clamp(l.innerCone, 0.0f, outer)}, {"outerConeAngle", outer}};
                if (l.type == LightType::kFrankenstein) light["extras"]["cellframe_type"] = "frankenstein";
            }
            if (l.castsShadows) light["extras"]["cellframe_casts_shadows"] = true;
            lights.push_back(std::move(light));
            addNode({{"name", l.name},
                     {"matrix", matrixJson(lookAlong(l.position, l.direction))},
                     {"extensions", {{"KHR_lights_punctual", {{"light", i}}}}}});
        }
        // The sun: a directional light shines down its node's −Z, so −Z = −(direction to the sun).
        lights.push_back({{"name", "sun"}, {"type", "directional"}, {"color", vec(m_scene.sun.color)},
                          {"intensity", m_scene.sun.intensity / kGltfLightScale}});
        addNode({{"name", "sun"},
                 {"matrix", matrixJson(lookAlong(glm::vec3(0.0f), -m_scene.sun.direction))},
                 {"extensions", {{"KHR_lights_punctual", {{"light", lights.size() - 1}}}}}});
        m_root["extensions"]["KHR_lights_punctual"]["lights"] = std::move(lights);

        json scene = {{"nodes", m_sceneNodes},
                      {"extras",
                       {{"cellframe_sky_color", vec(m_scene.skyColor)},
                        {"cellframe_ground_color", vec(m_scene.groundColor)},
                        {"cellframe_ambient", vec(m_scene.ambient)}}}};
        m_root["scenes"] = json::array({scene});
        m_root["scene"] = 0;
        return {};
    }

    const Scene& m_scene;
    std::string m_path;
    json m_root = json::object();
    BufferBuilder m_buffer;
    std::vector<int> m_meshIndex;  // scene mesh → glTF mesh, -1 when empty
    std::vector<size_t> m_sceneNodes;
    bool m_usesEmissiveStrength = false;
};

void appendU32(std::vector<uint8_t>& out, uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

}  // namespace

cf::Status exportGltf(const Scene& scene, const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext != ".glb" && ext != ".gltf")
        return cf::Error{"cannot export glTF", path, "the file name must end in .glb or .gltf", ExitCode::kUsage};

    Exporter exporter(scene, path);
    cf::Result<json> built = exporter.build();
    if (!built) return built.error();
    json& root = *built;
    std::vector<uint8_t>& bin = exporter.bin();

    if (ext == ".gltf") {
        root["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(bin);
        const std::string text = root.dump(1);
        return writeFileAtomic(path, std::span(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
    }
    // GLB (spec 4.4): header, JSON chunk padded with spaces, BIN chunk padded with zeros.
    std::string text = root.dump();
    while (text.size() % 4 != 0) text += ' ';
    const uint64_t total = 12 + 8 + text.size() + 8 + bin.size();
    if (total > UINT32_MAX) return cf::Error{"cannot export glTF", path, "the scene needs more than 4 GiB, GLB's limit"};
    std::vector<uint8_t> glb;
    glb.reserve(static_cast<size_t>(total));
    appendU32(glb, 0x46546C67);  // "glTF"
    appendU32(glb, 2);
    appendU32(glb, static_cast<uint32_t>(total));
    appendU32(glb, static_cast<uint32_t>(text.size()));
    appendU32(glb, 0x4E4F534A);  // "JSON"
    glb.insert(glb.end(), text.begin(), text.end());
    appendU32(glb, static_cast<uint32_t>(bin.size()));
    appendU32(glb, 0x004E4942);  // "BIN\0"
    glb.insert(glb.end(), bin.begin(), bin.end());
    return writeFileAtomic(path, glb);
}

}  // namespace cf::render
