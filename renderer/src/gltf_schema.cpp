// Stage 2 of the glTF loader (gltf_loader.cpp): the JSON, parsed separately with nlohmann,
// against the parts of the glTF schema the loader relies on — types, required properties, value
// ranges, every index reference, external files present. Trusts stage 1 (gltf_source.cpp) only
// for where the JSON text is and, for a GLB, how long its BIN chunk is; trusts nothing in the
// JSON. tinygltf accepts wrongly-typed files silently and indexes buffers with unchecked offsets,
// so nothing reaches it before this passes. Afterwards stage 3 (gltf_scene.h) may index every
// top-level array with the file's references, and read every property with its schema type.
//
// Every failure is a cf::Error{what, "<file>: <field path>", why}; the first one wins.
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <system_error>
#include <utility>

#include "gltf_internal.h"

namespace cf::render::gltf {
namespace {

// Extensions the loader understands; a file that *requires* any other one cannot be drawn right.
bool isSupportedExtension(const std::string& name) {
    return name == "KHR_lights_punctual" || name == "KHR_materials_emissive_strength";
}

// ---- 2. The schema check ----------------------------------------------------------------------

std::string kindOf(const json& j) {
    switch (j.type()) {
        case json::value_t::null: return "null";
        case json::value_t::boolean: return "a boolean";
        case json::value_t::number_integer:
        case json::value_t::number_unsigned: return "an integer";
        case json::value_t::number_float: return "a number";
        case json::value_t::string: return "a string";
        case json::value_t::array: return "an array";
        case json::value_t::object: return "an object";
        default: return "an unexpected value";
    }
}

int componentsOf(const std::string& type) {
    static const std::map<std::string, int> kCounts = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4},
                                                       {"MAT2", 4},   {"MAT3", 9}, {"MAT4", 16}};
    const auto it = kCounts.find(type);
    return it == kCounts.end() ? 0 : it->second;
}

// Where an external URI points, or an error reason. Relative paths and percent-encoding only.
std::optional<std::string> missingExternalFile(const std::string& uri, const std::filesystem::path& baseDir) {
    if (uri.find("://") != std::string::npos)
        return "'" + uri + "' is not a relative file path (only relative paths and data: URIs are supported)";
    std::string decoded;
    for (size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
            decoded += static_cast<char>(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            decoded += uri[i];
        }
    }
    const std::filesystem::path file = baseDir / decoded;
    std::error_code ec;
    if (std::filesystem::is_regular_file(file, ec)) return std::nullopt;
    return "'" + uri + "' not found (looked for " + file.string() + ")";
}

class SchemaCheck {
public:
    SchemaCheck(std::string file, std::filesystem::path baseDir, bool binary, size_t binChunkBytes)
        : m_file(std::move(file)), m_baseDir(std::move(baseDir)), m_binary(binary), m_binChunkBytes(binChunkBytes) {}

    cf::Status run(const json& root) {
        if (!root.is_object()) return cf::Error{"not a glTF file", m_file, "the top level is " + kindOf(root) + ", not an object"};
        check(root);
        if (m_error) return *m_error;
        return {};
    }

private:
    using Fn = std::function<bool(const json&, const std::string&)>;

    bool fail(const std::string& where, const std::string& why, const char* what = "invalid glTF") {
        if (!m_error) m_error = cf::Error{what, where.empty() ? m_file : m_file + ": " + where, why};
        return false;
    }

    static const json* find(const json& o, const char* key) {
        const auto it = o.find(key);
        return it == o.end() ? nullptr : &*it;
    }

    bool require(const json& o, const char* key, const std::string& path) {
        return o.contains(key) || fail(dot(path, key), "required property is missing");
    }

    bool uintValue(const json& j, const std::string& path, int64_t* out) {
        int64_t v = 0;
        if (j.is_number_unsigned()) {
            if (j.get<uint64_t>() > uint64_t{std::numeric_limits<int>::max()})
                return fail(path, "integer " + j.dump() + " is too large");
            v = static_cast<int64_t>(j.get<uint64_t>());
        } else if (j.is_number_integer()) {
            v = j.get<int64_t>();
        } else if (j.is_number_float()) {
            // JSON Schema's "integer" includes numbers such as 2.0.
            const double d = j.get<double>();
            if (!(d == std::floor(d)) || std::fabs(d) > std::numeric_limits<int>::max())
                return fail(path, "expected a non-negative integer, got " + formatNumber(d));
            v = static_cast<int64_t>(d);
        } else {
            return fail(path, "expected a non-negative integer, got " + kindOf(j));
        }
        if (v < 0) return fail(path, "expected a non-negative integer, got " + std::to_string(v));
        if (v > std::numeric_limits<int>::max()) return fail(path, "integer " + std::to_string(v) + " is too large");
        if (out) *out = v;
        return true;
    }

    bool numberValue(const json& j, const std::string& path, double* out) {
        if (!j.is_number()) return fail(path, "expected a number, got " + kindOf(j));
        const double d = j.get<double>();
        if (!std::isfinite(d)) return fail(path, "number is not finite");
        if (out) *out = d;
        return true;
    }

    bool optUint(const json& o, const char* key, const std::string& path, int64_t* out = nullptr) {
        const json* v = find(o, key);
        return !v || uintValue(*v, dot(path, key), out);
    }

    // A uint that indexes one of the file's arrays.
    bool optRef(const json& o, const char* key, const std::string& path, size_t count, const char* noun) {
        int64_t v = -1;
        if (!optUint(o, key, path, &v)) return false;
        return v < 0 || ref(v, count, dot(path, key), noun);
    }

    bool ref(int64_t index, size_t count, const std::string& path, const char* noun) {
        if (static_cast<uint64_t>(index) < count) return true;
        return fail(path, "index " + std::to_string(index) + " is out of range: the file has " + plural(count, noun));
    }

    bool optNumber(const json& o, const char* key, const std::string& path, double lo, double hi, double* out = nullptr) {
        const json* v = find(o, key);
        if (!v) return true;
        double d = 0;
        if (!numberValue(*v, dot(path, key), &d)) return false;
        if (d < lo || d > hi)
            return fail(dot(path, key), formatNumber(d) + " is outside [" + formatNumber(lo) + ", " + formatNumber(hi) + "]");
        if (out) *out = d;
        return true;
    }

    bool optString(const json& o, const char* key, const std::string& path, std::string* out = nullptr) {
        const json* v = find(o, key);
        if (!v) return true;
        if (!v->is_string()) return fail(dot(path, key), "expected a string, got " + kindOf(*v));
        if (out) *out = v->get<std::string>();
        return true;
    }

    bool optBool(const json& o, const char* key, const std::string& path) {
        const json* v = find(o, key);
        return !v || v->is_boolean() || fail(dot(path, key), "expected a boolean, got " + kindOf(*v));
    }

    // An array of exactly `length` numbers (any length >= 1 when length == 0), each in [lo, hi].
    bool optNumbers(const json& o, const char* key, const std::string& path, size_t length,
                    double lo = -std::numeric_limits<double>::max(), double hi = std::numeric_limits<double>::max()) {
        const json* v = find(o, key);
        if (!v) return true;
        const std::string p = dot(path, key);
        if (!v->is_array()) return fail(p, "expected an array of numbers, got " + kindOf(*v));
        if (length ? v->size() != length : v->empty())
            return fail(p, "expected " + (length ? plural(length, "number") : std::string("at least one number")) +
                               ", got " + std::to_string(v->size()));
        for (size_t i = 0; i < v->size(); ++i) {
            double d = 0;
            if (!numberValue((*v)[i], at(p, i), &d)) return false;
            if (d < lo || d > hi)
                return fail(at(p, i), formatNumber(d) + " is outside [" + formatNumber(lo) + ", " + formatNumber(hi) + "]");
        }
        return true;
    }

    // An array of indices into an array of `count` `noun`s.
    bool optRefs(const json& o, const char* key, const std::string& path, size_t count, const char* noun) {
        const json* v = find(o, key);
        if (!v) return true;
        const std::string p = dot(path, key);
        if (!v->is_array()) return fail(p, "expected an array of indices, got " + kindOf(*v));
        for (size_t i = 0; i < v->size(); ++i) {
            int64_t index = 0;
            if (!uintValue((*v)[i], at(p, i), &index) || !ref(index, count, at(p, i), noun)) return false;
        }
        return true;
    }

    bool optObject(const json& o, const char* key, const std::string& path, const Fn& fn) {
        const json* v = find(o, key);
        if (!v) return true;
        const std::string p = dot(path, key);
        if (!v->is_object()) return fail(p, "expected an object, got " + kindOf(*v));
        return checkCommon(*v, p) && fn(*v, p);
    }

    bool optObjectArray(const json& o, const char* key, const std::string& path, const Fn& fn) {
        const json* v = find(o, key);
        if (!v) return true;
        const std::string p = dot(path, key);
        if (!v->is_array()) return fail(p, "expected an array, got " + kindOf(*v));
        for (size_t i = 0; i < v->size(); ++i) {
            const json& e = (*v)[i];
            if (!e.is_object()) return fail(at(p, i), "expected an object, got " + kindOf(e));
            if (!checkCommon(e, at(p, i)) || !fn(e, at(p, i))) return false;
        }
        return true;
    }

    // Properties every glTF object may carry: extensions (an object of objects), extras, name.
    bool checkCommon(const json& o, const std::string& path) {
        if (!optString(o, "name", path)) return false;
        const json* ext = find(o, "extensions");
        if (!ext) return true;
        const std::string p = dot(path, "extensions");
        if (!ext->is_object()) return fail(p, "expected an object, got " + kindOf(*ext));
        for (const auto& [name, value] : ext->items())
            if (!value.is_object()) return fail(dot(p, name), "expected an object, got " + kindOf(value));
        return true;
    }

    static size_t countOf(const json& root, const char* key) {
        const json* v = find(root, key);
        return v && v->is_array() ? v->size() : 0;
    }

    bool textureInfo(const json& o, const char* key, const std::string& path) {
        return optObject(o, key, path, [&](const json& t, const std::string& p) {
            return optUint(t, "index", p) && optUint(t, "texCoord", p) && optNumber(t, "scale", p, -1e30, 1e30) &&
                   optNumber(t, "strength", p, 0, 1) && require(t, "index", p) &&
                   optRef(t, "index", p, m_counts.at("textures"), "texture");
        });
    }

    void check(const json& root) {
        static const char* kArrays[] = {"scenes",   "nodes",    "meshes",  "accessors", "bufferViews",
                                        "buffers",  "materials", "textures", "images",   "samplers",
                                        "cameras",  "skins",    "animations"};
        // Top-level collections are arrays of objects; their sizes bound every reference.
        for (const char* key : kArrays) {
            const json* v = find(root, key);
            if (v && !v->is_array()) {
                fail(key, "expected an array, got " + kindOf(*v));
                return;
            }
            m_counts[key] = countOf(root, key);
        }
        m_counts["lights"] = 0;
        if (const json* ext = find(root, "extensions"); ext && ext->is_object())
            if (const json* l = find(*ext, "KHR_lights_punctual"); l && l->is_object())
                if (const json* lights = find(*l, "lights"); lights && lights->is_array()) m_counts["lights"] = lights->size();
        const auto n = [&](const char* key) { return m_counts.at(key); };

        const bool ok =
            require(root, "asset", "") &&
            optObject(root, "asset", "", [&](const json& a, const std::string& p) {
                std::string version, minVersion;
                if (!optString(a, "version", p, &version) || !optString(a, "minVersion", p, &minVersion) ||
                    !optString(a, "generator", p) || !optString(a, "copyright", p) || !require(a, "version", p))
                    return false;
                // 2.x files load (the spec's forward compatibility); minVersion says when they must not.
                if (version.rfind("2.", 0) != 0)
                    return fail(dot(p, "version"), "version '" + version + "' is not 2.x (glTF 1.0 is not supported)");
                if (!minVersion.empty() && minVersion != "2.0")
                    return fail(dot(p, "minVersion"), "the file needs glTF " + minVersion + " (this loader reads 2.0)");
                return true;
            }) &&
            checkCommon(root, "") && checkExtensionLists(root) && optRef(root, "scene", "", n("scenes"), "scene") &&
            optObjectArray(root, "scenes", "",
                           [&](const json& s, const std::string& p) { return optRefs(s, "nodes", p, n("nodes"), "node"); }) &&
            optObjectArray(root, "nodes", "", [&](const json& o, const std::string& p) { return checkNode(o, p); }) &&
            optObjectArray(root, "meshes", "", [&](const json& o, const std::string& p) { return checkMesh(o, p); }) &&
            optObjectArray(root, "accessors", "", [&](const json& o, const std::string& p) { return checkAccessor(o, p); }) &&
            optObjectArray(root, "bufferViews", "", [&](const json& o, const std::string& p) { return checkBufferView(root, o, p); }) &&
            optObjectArray(root, "buffers", "", [&](const json& o, const std::string& p) { return checkBuffer(o, p); }) &&
            optObjectArray(root, "materials", "", [&](const json& o, const std::string& p) { return checkMaterial(o, p); }) &&
            optObjectArray(root, "textures", "",
                           [&](const json& o, const std::string& p) {
                               return optRef(o, "source", p, n("images"), "image") &&
                                      optRef(o, "sampler", p, n("samplers"), "sampler");
                           }) &&
            optObjectArray(root, "images", "", [&](const json& o, const std::string& p) { return checkImage(o, p); }) &&
            optObjectArray(root, "samplers", "",
                           [&](const json& o, const std::string& p) {
                               return optUint(o, "magFilter", p) && optUint(o, "minFilter", p) && optUint(o, "wrapS", p) &&
                                      optUint(o, "wrapT", p);
                           }) &&
            optObjectArray(root, "cameras", "", [&](const json& o, const std::string& p) { return checkCamera(o, p); }) &&
            optObjectArray(root, "skins", "",
                           [&](const json& o, const std::string& p) {
                               return optRefs(o, "joints", p, n("nodes"), "node") && optRef(o, "skeleton", p, n("nodes"), "node") &&
                                      optRef(o, "inverseBindMatrices", p, n("accessors"), "accessor");
                           }) &&
            optObjectArray(root, "animations", "", [](const json&, const std::string&) { return true; }) &&
            optObject(root, "extensions", "", [&](const json& e, const std::string& p) {
                return optObject(e, "KHR_lights_punctual", p, [&](const json& l, const std::string& lp) {
                    return optObjectArray(l, "lights", lp, [&](const json& o, const std::string& op) { return checkLight(o, op); });
                });
            });
        (void)ok;  // the first failure is in m_error
    }

    bool checkExtensionLists(const json& root) {
        for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
            const json* v = find(root, key);
            if (!v) continue;
            if (!v->is_array()) return fail(key, "expected an array of strings, got " + kindOf(*v));
            for (size_t i = 0; i < v->size(); ++i) {
                if (!(*v)[i].is_string()) return fail(at(key, i), "expected a string, got " + kindOf((*v)[i]));
                const std::string name = (*v)[i].get<std::string>();
                if (std::strcmp(key, "extensionsRequired") == 0 && !isSupportedExtension(name))
                    return fail(at(key, i), "the file requires extension " + name + ", which is not supported",
                                "unsupported glTF");
            }
        }
        return true;
    }

    bool checkNode(const json& o, const std::string& p) {
        const auto n = [&](const char* key) { return m_counts.at(key); };
        if (!(optRef(o, "camera", p, n("cameras"), "camera") && optRef(o, "mesh", p, n("meshes"), "mesh") &&
              optRef(o, "skin", p, n("skins"), "skin") && optRefs(o, "children", p, n("nodes"), "node") &&
              optNumbers(o, "matrix", p, 16) && optNumbers(o, "rotation", p, 4, -1, 1) &&
              optNumbers(o, "scale", p, 3) && optNumbers(o, "translation", p, 3) && optNumbers(o, "weights", p, 0)))
            return false;
        if (o.contains("matrix") && (o.contains("rotation") || o.contains("scale") || o.contains("translation")))
            return fail(dot(p, "matrix"), "a node has either a matrix or translation/rotation/scale, not both");
        return optObject(o, "extensions", p, [&](const json& e, const std::string& ep) {
            return optObject(e, "KHR_lights_punctual", ep, [&](const json& l, const std::string& lp) {
                return require(l, "light", lp) && optRef(l, "light", lp, n("lights"), "light");
            });
        });
    }

    bool checkMesh(const json& o, const std::string& p) {
        return require(o, "primitives", p) && optNumbers(o, "weights", p, 0) &&
               optObjectArray(o, "primitives", p, [&](const json& prim, const std::string& pp) {
                   const size_t accessors = m_counts.at("accessors");
                   int64_t mode = 4;
                   if (!(require(prim, "attributes", pp) && optRef(prim, "indices", pp, accessors, "accessor") &&
                         optRef(prim, "material", pp, m_counts.at("materials"), "material") &&
                         optUint(prim, "mode", pp, &mode)))
                       return false;
                   if (mode > 6) return fail(dot(pp, "mode"), "mode " + std::to_string(mode) + " is not 0..6");
                   auto attributes = [&](const json& a, const std::string& ap) {
                       for (const auto& [name, index] : a.items()) {
                           int64_t i = 0;
                           if (!uintValue(index, dot(ap, name), &i) || !ref(i, accessors, dot(ap, name), "accessor"))
                               return false;
                       }
                       return true;
                   };
                   if (!optObject(prim, "attributes", pp, attributes)) return false;
                   if (const json* t = find(prim, "targets")) {
                       if (!t->is_array()) return fail(dot(pp, "targets"), "expected an array, got " + kindOf(*t));
                       for (size_t i = 0; i < t->size(); ++i) {
                           const std::string tp = at(dot(pp, "targets"), i);
                           if (!(*t)[i].is_object()) return fail(tp, "expected an object, got " + kindOf((*t)[i]));
                           if (!attributes((*t)[i], tp)) return false;
                       }
                   }
                   return true;
               });
    }

    bool checkAccessor(const json& o, const std::string& p) {
        int64_t componentType = 0, count = 0;
        std::string type;
        if (!(optRef(o, "bufferView", p, m_counts.at("bufferViews"), "bufferView") && optUint(o, "byteOffset", p) &&
              optUint(o, "componentType", p, &componentType) && optBool(o, "normalized", p) &&
              optUint(o, "count", p, &count) && optString(o, "type", p, &type) && optNumbers(o, "max", p, 0) &&
              optNumbers(o, "min", p, 0) && require(o, "componentType", p) && require(o, "count", p) &&
              require(o, "type", p)))
            return false;
        if (componentSize(componentType) == 0)
            return fail(dot(p, "componentType"), std::to_string(componentType) + " is not a glTF component type");
        if (componentsOf(type) == 0) return fail(dot(p, "type"), "'" + type + "' is not SCALAR, VECn or MATn");
        if (count < 1) return fail(dot(p, "count"), "count must be at least 1");
        return optObject(o, "sparse", p, [&](const json& s, const std::string& sp) {
            const size_t views = m_counts.at("bufferViews");
            return optUint(s, "count", sp) && require(s, "count", sp) && require(s, "indices", sp) &&
                   require(s, "values", sp) &&
                   optObject(s, "indices", sp,
                             [&](const json& i, const std::string& ip) {
                                 return require(i, "bufferView", ip) && optRef(i, "bufferView", ip, views, "bufferView") &&
                                        optUint(i, "byteOffset", ip) && optUint(i, "componentType", ip) &&
                                        require(i, "componentType", ip);
                             }) &&
                   optObject(s, "values", sp, [&](const json& v, const std::string& vp) {
                       return require(v, "bufferView", vp) && optRef(v, "bufferView", vp, views, "bufferView") &&
                              optUint(v, "byteOffset", vp);
                   });
        });
    }

    bool checkBufferView(const json& root, const json& o, const std::string& p) {
        int64_t buffer = -1, offset = 0, length = 0, stride = 0;
        if (!(optUint(o, "buffer", p, &buffer) && optUint(o, "byteOffset", p, &offset) &&
              optUint(o, "byteLength", p, &length) && optUint(o, "byteStride", p, &stride) && optUint(o, "target", p) &&
              require(o, "buffer", p) && require(o, "byteLength", p) &&
              ref(buffer, m_counts.at("buffers"), dot(p, "buffer"), "buffer")))
            return false;
        if (length < 1) return fail(dot(p, "byteLength"), "byteLength must be at least 1");
        if (o.contains("byteStride") && (stride < 4 || stride > 252 || stride % 4 != 0))
            return fail(dot(p, "byteStride"), "byteStride " + std::to_string(stride) + " is not a multiple of 4 in [4, 252]");
        // tinygltf reads images straight from buffer + byteOffset: the range must hold.
        int64_t bufferLength = 0;
        const json& b = root.at("buffers").at(static_cast<size_t>(buffer));
        const json* bl = b.is_object() ? find(b, "byteLength") : nullptr;
        if (bl && uintValue(*bl, at("buffers", static_cast<size_t>(buffer)) + ".byteLength", &bufferLength) &&
            offset + length > bufferLength)
            return fail(p, "byteOffset " + std::to_string(offset) + " + byteLength " + std::to_string(length) + " = " +
                               std::to_string(offset + length) + " > buffers[" + std::to_string(buffer) +
                               "].byteLength " + std::to_string(bufferLength));
        return !m_error;
    }

    bool checkBuffer(const json& o, const std::string& p) {
        int64_t length = 0;
        std::string uri;
        if (!(optString(o, "uri", p, &uri) && optUint(o, "byteLength", p, &length) && require(o, "byteLength", p)))
            return false;
        if (length < 1) return fail(dot(p, "byteLength"), "byteLength must be at least 1");
        if (uri.empty() && !o.contains("uri")) {
            // Only a GLB's first buffer may leave out the uri: it is the BIN chunk.
            if (!m_binary || p != "buffers[0]")
                return fail(dot(p, "uri"), "required property is missing (only a GLB's buffer 0 may omit it)");
            if (static_cast<uint64_t>(length) > m_binChunkBytes)
                return fail(dot(p, "byteLength"), "byteLength " + std::to_string(length) + " > the GLB's BIN chunk (" +
                                                      std::to_string(m_binChunkBytes) + " bytes)");
            return true;
        }
        if (uri.rfind("data:", 0) == 0) return true;  // decoded and size-checked by tinygltf
        if (auto why = missingExternalFile(uri, m_baseDir)) return fail(dot(p, "uri"), *why, "cannot read glTF buffer");
        return true;
    }

    bool checkImage(const json& o, const std::string& p) {
        std::string uri;
        if (!(optString(o, "uri", p, &uri) && optString(o, "mimeType", p) &&
              optRef(o, "bufferView", p, m_counts.at("bufferViews"), "bufferView")))
            return false;
        if (o.contains("uri") == o.contains("bufferView"))
            return fail(p, "an image has exactly one of uri and bufferView");
        if (o.contains("bufferView") && !o.contains("mimeType"))
            return fail(dot(p, "mimeType"), "required with bufferView");
        if (o.contains("uri") && uri.rfind("data:", 0) != 0)
            if (auto why = missingExternalFile(uri, m_baseDir)) return fail(dot(p, "uri"), *why, "cannot read glTF image");
        return true;
    }

    bool checkMaterial(const json& o, const std::string& p) {
        std::string alphaMode = "OPAQUE";
        if (!(optObject(o, "pbrMetallicRoughness", p,
                        [&](const json& m, const std::string& mp) {
                            return optNumbers(m, "baseColorFactor", mp, 4, 0, 1) && textureInfo(m, "baseColorTexture", mp) &&
                                   optNumber(m, "metallicFactor", mp, 0, 1) && optNumber(m, "roughnessFactor", mp, 0, 1) &&
                                   textureInfo(m, "metallicRoughnessTexture", mp);
                        }) &&
              textureInfo(o, "normalTexture", p) && textureInfo(o, "occlusionTexture", p) &&
              textureInfo(o, "emissiveTexture", p) && optNumbers(o, "emissiveFactor", p, 3, 0, 1) &&
              optString(o, "alphaMode", p, &alphaMode) && optNumber(o, "alphaCutoff", p, 0, 1e30) &&
              optBool(o, "doubleSided", p)))
            return false;
        if (alphaMode != "OPAQUE" && alphaMode != "MASK" && alphaMode != "BLEND")
            return fail(dot(p, "alphaMode"), "'" + alphaMode + "' is not OPAQUE, MASK or BLEND");
        return optObject(o, "extensions", p, [&](const json& e, const std::string& ep) {
            return optObject(e, "KHR_materials_emissive_strength", ep, [&](const json& s, const std::string& sp) {
                return optNumber(s, "emissiveStrength", sp, 0, 1e30);
            });
        });
    }

    bool checkCamera(const json& o, const std::string& p) {
        std::string type;
        if (!(optString(o, "type", p, &type) && require(o, "type", p))) return false;
        if (type == "perspective") {
            double znear = 0, zfar = 0;
            const double kHuge = 1e30;
            return require(o, "perspective", p) &&
                   optObject(o, "perspective", p, [&](const json& c, const std::string& cp) {
                       double yfov = 0;
                       if (!(optNumber(c, "yfov", cp, 0, kHuge, &yfov) && optNumber(c, "znear", cp, 0, kHuge, &znear) &&
                             optNumber(c, "zfar", cp, 0, kHuge, &zfar) && optNumber(c, "aspectRatio", cp, 0, kHuge) &&
                             require(c, "yfov", cp) && require(c, "znear", cp)))
                           return false;
                       if (yfov <= 0 || yfov >= M_PI) return fail(dot(cp, "yfov"), formatNumber(yfov) + " is not in (0, π)");
                       if (znear <= 0) return fail(dot(cp, "znear"), "znear must be > 0");
                       if (c.contains("zfar") && zfar <= znear)
                           return fail(dot(cp, "zfar"), "zfar " + formatNumber(zfar) + " <= znear " + formatNumber(znear));
                       if (c.contains("aspectRatio") && c["aspectRatio"].get<double>() <= 0)
                           return fail(dot(cp, "aspectRatio"), "aspectRatio must be > 0");
                       return true;
                   });
        }
        if (type == "orthographic") {
            return require(o, "orthographic", p) &&
                   optObject(o, "orthographic", p, [&](const json& c, const std::string& cp) {
                       const double kHuge = 1e30;
                       double xmag = 0, ymag = 0, znear = 0, zfar = 0;
                       if (!(optNumber(c, "xmag", cp, -kHuge, kHuge, &xmag) && optNumber(c, "ymag", cp, -kHuge, kHuge, &ymag) &&
                             optNumber(c, "znear", cp, 0, kHuge, &znear) && optNumber(c, "zfar", cp, 0, kHuge, &zfar) &&
                             require(c, "xmag", cp) && require(c, "ymag", cp) && require(c, "znear", cp) &&
                             require(c, "zfar", cp)))
                           return false;
                       if (xmag == 0) return fail(dot(cp, "xmag"), "xmag must not be zero");
                       if (ymag == 0) return fail(dot(cp, "ymag"), "ymag must not be zero");
                       if (zfar <= znear)
                           return fail(dot(cp, "zfar"), "zfar " + formatNumber(zfar) + " <= znear " + formatNumber(znear));
                       return true;
                   });
        }
        return fail(dot(p, "type"), "'" + type + "' is not perspective or orthographic");
    }

    bool checkLight(const json& o, const std::string& p) {
        std::string type;
        double range = 1;
        if (!(optString(o, "type", p, &type) && require(o, "type", p) && optNumbers(o, "color", p, 3, 0, 1e30) &&
              optNumber(o, "intensity", p, 0, 1e30) && optNumber(o, "range", p, 0, 1e30, &range)))
            return false;
        if (type != "point" && type != "spot" && type != "directional")
            return fail(dot(p, "type"), "'" + type + "' is not point, spot or directional");
        if (range <= 0) return fail(dot(p, "range"), "range must be > 0");
        if (type == "spot" && !require(o, "spot", p)) return false;
        return optObject(o, "spot", p, [&](const json& s, const std::string& sp) {
            double inner = 0, outer = M_PI / 4;
            if (!(optNumber(s, "innerConeAngle", sp, 0, M_PI / 2, &inner) &&
                  optNumber(s, "outerConeAngle", sp, 0, M_PI / 2, &outer)))
                return false;
            if (outer <= 0) return fail(dot(sp, "outerConeAngle"), "outerConeAngle must be > 0");
            if (inner > outer)
                return fail(dot(sp, "innerConeAngle"),
                            "innerConeAngle " + formatNumber(inner) + " > outerConeAngle " + formatNumber(outer));
            return true;
        });
    }

    std::string m_file;
    std::filesystem::path m_baseDir;
    bool m_binary;
    size_t m_binChunkBytes;
    std::map<std::string, size_t> m_counts;
    std::optional<cf::Error> m_error;
};

}  // namespace

cf::Status checkSchema(const json& root, const std::string& file, const std::filesystem::path& baseDir, bool binary,
                       size_t binChunkBytes) {
    return SchemaCheck(file, baseDir, binary, binChunkBytes).run(root);
}

}  // namespace cf::render::gltf
