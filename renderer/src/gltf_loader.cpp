// glTF 2.0 → Scene. Three stages, each trusting only what the previous one proved:
//
//   1. readSource: the file's bytes; a GLB's header and chunks are checked here.
//   2. SchemaCheck: the JSON (parsed separately with nlohmann) against the parts of the glTF
//      schema the loader relies on — types, required properties, value ranges, every index
//      reference, external files present. tinygltf accepts wrongly-typed files silently and
//      indexes buffers with unchecked offsets, so nothing reaches it before this passes.
//   3. tinygltf parses the file (buffers, data URIs; images are kept encoded), then SceneBuilder
//      walks the node graph and decodes what the scene uses: accessor byte ranges, index values
//      and NaN/Inf are checked as the data is read.
//
// Every failure is a cf::Error{what, "<file>: <field path>", why, kBadInput}.
#include "renderer/gltf.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <system_error>
#include <utility>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <nlohmann/json.hpp>
#include <stb/stb_image.h>
#include <tiny_gltf.h>

namespace cf::render {

// ---- The material and light mapping (shared with the exporter) ------------------------------

namespace {
constexpr float kMinSpecPower = 1.0f;
constexpr float kMaxSpecPower = 2048.0f;
constexpr float kDielectricF0 = 0.04f;
}  // namespace

float specPowerFromRoughness(float roughness) {
    // Walter et al.'s Beckmann/Blinn-Phong equivalence: power = 2/α² − 2 for the GGX α = r².
    const float alpha = std::max(roughness * roughness, 1e-4f);
    return std::clamp(2.0f / (alpha * alpha) - 2.0f, kMinSpecPower, kMaxSpecPower);
}

float roughnessFromSpecPower(float specPower) {
    const float p = std::clamp(specPower, kMinSpecPower, kMaxSpecPower);
    return std::sqrt(std::sqrt(2.0f / (p + 2.0f)));
}

float specIntensityFromMetallic(float metallic) {
    return kDielectricF0 + (1.0f - kDielectricF0) * std::clamp(metallic, 0.0f, 1.0f);
}

float metallicFromSpecIntensity(float specIntensity) {
    return std::clamp((specIntensity - kDielectricF0) / (1.0f - kDielectricF0), 0.0f, 1.0f);
}

float rangeFromIntensity(float intensity) {
    return std::clamp(std::sqrt(std::max(intensity, 0.0f) / kGltfLightCutoff), 0.1f, 10000.0f);
}

namespace {

using json = nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;      // "glTF"
constexpr uint32_t kGlbChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kGlbChunkBin = 0x004E4942;   // "BIN\0"
constexpr size_t kMaxJsonDepth = 128;           // far deeper than any glTF; bounds recursion in tinygltf
// Budgets that keep a small hostile file (one accessor decoded by a thousand primitives, a
// highly compressible giant PNG) from exhausting memory. Far above any scene this renderer draws.
constexpr uint64_t kMaxImagePixels = uint64_t{16384} * 16384;
constexpr uint64_t kMaxSceneTexels = uint64_t{1} << 28;          // 1 GiB of A8R8G8B8
constexpr uint64_t kMaxSceneElements = uint64_t{1} << 26;        // attribute elements + indices, all meshes
constexpr size_t kMaxAccessorWithoutData = size_t{1} << 20;      // zero-filled accessors
constexpr size_t kMaxNotes = 64;

// Extensions the loader understands; a file that *requires* any other one cannot be drawn right.
bool isSupportedExtension(const std::string& name) {
    return name == "KHR_lights_punctual" || name == "KHR_materials_emissive_strength";
}

std::string at(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }
std::string dot(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

std::string plural(size_t n, const char* noun) {
    return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

std::string formatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

// ---- 1. The file ------------------------------------------------------------------------------

struct Source {
    std::vector<uint8_t> bytes;
    bool binary = false;
    size_t jsonOffset = 0, jsonSize = 0;  // the JSON text (the whole file, or the GLB's JSON chunk)
};

uint32_t readU32(const std::vector<uint8_t>& b, size_t offset) {
    return uint32_t{b[offset]} | uint32_t{b[offset + 1]} << 8 | uint32_t{b[offset + 2]} << 16 |
           uint32_t{b[offset + 3]} << 24;
}

cf::Result<Source> readSource(const std::string& path) {
    auto ioError = [&](const std::string& why) { return cf::Error{"cannot read file", path, why}; };
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return ioError("it is a directory");
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return ioError(std::error_code(errno, std::generic_category()).message());
    Source src;
    uint8_t chunk[65536];
    size_t n = 0;
    while ((n = std::fread(chunk, 1, sizeof chunk, f)) > 0) {
        src.bytes.insert(src.bytes.end(), chunk, chunk + n);
        // tinygltf takes 32-bit sizes.
        if (src.bytes.size() > std::numeric_limits<uint32_t>::max()) {
            std::fclose(f);
            return ioError("file is larger than 4 GiB");
        }
    }
    const bool readFailed = std::ferror(f) != 0;
    std::fclose(f);
    if (readFailed) return ioError("read error");
    if (src.bytes.empty()) return cf::Error{"not a glTF file", path, "file is empty"};

    const std::vector<uint8_t>& b = src.bytes;
    const bool hasMagic = b.size() >= 4 && readU32(b, 0) == kGlbMagic;
    const std::string ext = std::filesystem::path(path).extension().string();
    if (!hasMagic) {
        if (ext == ".glb" || ext == ".GLB")
            return cf::Error{"not a glTF file", path, "a .glb file must start with the magic 'glTF'"};
        src.jsonSize = b.size();
        return src;
    }
    // GLB: 12-byte header {magic, version, length}, then chunks {length, type, data}; JSON first.
    auto bad = [&](const std::string& why) { return cf::Error{"invalid GLB", path, why}; };
    src.binary = true;
    if (b.size() < 20) return bad("file is " + std::to_string(b.size()) + " bytes, shorter than a GLB header");
    const uint32_t version = readU32(b, 4), length = readU32(b, 8);
    if (version != 2) return bad("GLB version " + std::to_string(version) + " (only 2 is supported)");
    if (length > b.size())
        return bad("header length " + std::to_string(length) + " > file size " + std::to_string(b.size()) +
                   " (truncated file?)");
    const uint32_t jsonLength = readU32(b, 12), jsonType = readU32(b, 16);
    if (jsonType != kGlbChunkJson) return bad("the first chunk is not JSON");
    if (jsonLength == 0 || uint64_t{20} + jsonLength > length)
        return bad("JSON chunk length " + std::to_string(jsonLength) + " runs past the end of the file");
    src.jsonOffset = 20;
    src.jsonSize = jsonLength;
    const uint64_t binHeader = uint64_t{20} + jsonLength;
    if (binHeader < length) {
        if (binHeader % 4 != 0) return bad("JSON chunk length " + std::to_string(jsonLength) + " is not a multiple of 4");
        if (binHeader + 8 > length) return bad("truncated chunk header after the JSON chunk");
        const uint32_t binLength = readU32(b, binHeader), binType = readU32(b, binHeader + 4);
        if (binType == kGlbChunkBin && binHeader + 8 + binLength > length)
            return bad("BIN chunk length " + std::to_string(binLength) + " runs past the end of the file");
        if (binType == kGlbChunkBin && binLength % 4 != 0)
            return bad("BIN chunk length " + std::to_string(binLength) + " is not a multiple of 4");
    }
    return src;
}

// Nesting depth of JSON text, counted without recursion (strings skipped).
size_t jsonDepth(const char* text, size_t size) {
    size_t depth = 0, deepest = 0;
    bool inString = false;
    for (size_t i = 0; i < size; ++i) {
        const char c = text[i];
        if (inString) {
            if (c == '\\') ++i;
            else if (c == '"') inString = false;
        } else if (c == '"') {
            inString = true;
        } else if (c == '[' || c == '{') {
            deepest = std::max(deepest, ++depth);
        } else if ((c == ']' || c == '}') && depth > 0) {
            --depth;
        }
    }
    return deepest;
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

int componentSize(int64_t componentType) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
        default: return 0;
    }
}

const char* componentTypeName(int componentType) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
        case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
        default: return "?";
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

// tinygltf calls this for every image: keep the encoded bytes; the builder decodes only the
// images materials use, and reports a failure against the image's field path.
bool keepEncodedImage(tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                      int size, void*) {
    image->image.assign(bytes, bytes + std::max(size, 0));
    image->as_is = true;
    return true;
}

// ---- 3. Building the scene ----------------------------------------------------------------------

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

const Format kPositionFormat{3, {TINYGLTF_COMPONENT_TYPE_FLOAT}, true};
const Format kNormalFormat{3, {TINYGLTF_COMPONENT_TYPE_FLOAT}, true};
const Format kTangentFormat{4, {TINYGLTF_COMPONENT_TYPE_FLOAT}, true};
const Format kTexcoordFormat{
    2, {TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT}, true};
const Format kIndexFormat{
    1,
    {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT},
    false};

std::string typeName(int components) {
    return components == 1 ? "SCALAR" : "VEC" + std::to_string(components);
}

glm::vec3 anyPerpendicular(const glm::vec3& n) {
    const glm::vec3 axis = std::fabs(n.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
    return glm::normalize(glm::cross(axis, n));
}

uint32_t packArgb(const uint8_t* rgba) {
    return uint32_t{rgba[3]} << 24 | uint32_t{rgba[0]} << 16 | uint32_t{rgba[1]} << 8 | uint32_t{rgba[2]};
}

float srgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

class SceneBuilder {
public:
    SceneBuilder(std::string file, const tinygltf::Model& model, GltfLoadReport& report)
        : m_file(std::move(file)), m_model(model), m_report(report) {}

    cf::Result<Scene> build() {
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

    // Charges `elements` decoded vertices/indices to the scene's budget.
    cf::Status spend(uint64_t elements, const std::string& path) {
        m_elements += elements;
        if (m_elements > kMaxSceneElements)
            return error(path, "the scene decodes to more than " + std::to_string(kMaxSceneElements) +
                                   " vertices and indices (the loader's limit)", "unsupported glTF");
        return {};
    }

    // Every node has at most one parent and the hierarchy has no cycle (spec 3.5.1).
    cf::Status checkNodeGraph() {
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

    cf::Result<glm::mat4> localTransform(const tinygltf::Node& node, const std::string& path) {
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

    void readSceneExtras(const tinygltf::Value& extras) {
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

    // ---- accessors ----

    cf::Result<AccessorView> accessorView(int accessorIndex, const std::string& usedBy, const Format& format) {
        const auto ai = static_cast<size_t>(accessorIndex);
        const tinygltf::Accessor& acc = m_model.accessors[ai];
        const std::string path = at("accessors", ai);
        const std::string use = " (used by " + usedBy + ")";
        if (acc.sparse.isSparse) return error(dot(path, "sparse"), "sparse accessors are not supported" + use, "unsupported glTF");
        const int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
        if (comps != format.components)
            return error(dot(path, "type"), "expected " + typeName(format.components) + ", got a " + std::to_string(comps) +
                                                "-component type" + use);
        if (std::find(format.componentTypes.begin(), format.componentTypes.end(), acc.componentType) == format.componentTypes.end())
            return error(dot(path, "componentType"), std::string(componentTypeName(acc.componentType)) + " is not allowed here" + use);
        const bool isInteger = acc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT;
        if (isInteger && acc.normalized != format.integersNormalized)
            return error(dot(path, "normalized"), std::string("must be ") + (format.integersNormalized ? "true" : "false") +
                                                      " for " + componentTypeName(acc.componentType) + use);
        AccessorView v;
        v.count = acc.count;
        v.componentType = acc.componentType;
        v.components = comps;
        v.normalized = acc.normalized;
        if (acc.bufferView < 0) {  // all zeros, as the spec says
            if (acc.count > kMaxAccessorWithoutData)
                return error(dot(path, "count"), "count " + std::to_string(acc.count) + " without a bufferView (at most " +
                                                     std::to_string(kMaxAccessorWithoutData) + ")" + use, "unsupported glTF");
            return v;
        }

        const auto vi = static_cast<size_t>(acc.bufferView);
        const tinygltf::BufferView& view = m_model.bufferViews[vi];
        const tinygltf::Buffer& buffer = m_model.buffers[static_cast<size_t>(view.buffer)];
        const size_t compSize = static_cast<size_t>(componentSize(acc.componentType));
        const size_t elementSize = compSize * static_cast<size_t>(comps);
        const size_t stride = view.byteStride ? view.byteStride : elementSize;
        if (stride < elementSize)
            return error(at("bufferViews", vi) + ".byteStride",
                         "byteStride " + std::to_string(stride) + " < element size " + std::to_string(elementSize) + use);
        if (acc.byteOffset % compSize != 0 || view.byteOffset % compSize != 0)
            return error(dot(path, "byteOffset"), "not aligned to the " + std::to_string(compSize) + "-byte component size" + use);
        // Overflow-safe: counts and offsets are < 2^31, stride <= 252.
        const uint64_t end = uint64_t{acc.byteOffset} + uint64_t{acc.count - 1} * stride + elementSize;
        if (end > view.byteLength)
            return error(path, "byteOffset " + std::to_string(acc.byteOffset) + " + " + std::to_string(acc.count) +
                                   " elements × stride " + std::to_string(stride) + " needs " + std::to_string(end) +
                                   " bytes > bufferViews[" + std::to_string(vi) + "].byteLength " +
                                   std::to_string(view.byteLength) + use);
        if (uint64_t{view.byteOffset} + view.byteLength > buffer.data.size())
            return error(at("bufferViews", vi), "byteOffset " + std::to_string(view.byteOffset) + " + byteLength " +
                                                    std::to_string(view.byteLength) + " > buffer size " +
                                                    std::to_string(buffer.data.size()) + use);
        v.bytes = buffer.data.data() + view.byteOffset + acc.byteOffset;
        v.stride = stride;
        return v;
    }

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

    // ---- meshes ----

    cf::Status addMeshInstance(const tinygltf::Node& node, int nodeIndex, const glm::mat4& world) {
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
            m_scene.objects.push_back(std::move(o));
        }
        return {};
    }

    // The scene mesh of primitive p of mesh mi (decoded once however many nodes use it); -1 for
    // a primitive that draws no triangles.
    cf::Result<int> meshFor(size_t mi, size_t p) {
        const auto key = std::make_pair(mi, p);
        if (auto it = m_meshes.find(key); it != m_meshes.end()) return it->second;
        cf::Result<int> r = decodePrimitive(mi, p);
        if (r) m_meshes[key] = *r;
        return r;
    }

    cf::Result<int> decodePrimitive(size_t mi, size_t p) {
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

    std::vector<uint32_t> toTriangleList(const std::vector<uint32_t>& in, int mode, const std::string& path) {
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
    static void flatten(Mesh& mesh) {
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
    void repairNormals(Mesh& mesh, const std::string& path) {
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

    // Per-vertex tangents from the UV gradients (Lengyel), orthogonalised against the normal.
    static void computeTangents(Mesh& mesh) {
        const size_t n = mesh.positions.size();
        std::vector<glm::vec3> sdir(n, glm::vec3(0.0f)), tdir(n, glm::vec3(0.0f));
        if (!mesh.uvs.empty()) {
            for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
                const uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
                const glm::vec3 e1 = mesh.positions[b] - mesh.positions[a], e2 = mesh.positions[c] - mesh.positions[a];
                const glm::vec2 d1 = mesh.uvs[b] - mesh.uvs[a], d2 = mesh.uvs[c] - mesh.uvs[a];
                const float det = d1.x * d2.y - d2.x * d1.y;
                if (std::fabs(det) < 1e-20f) continue;
                const float r = 1.0f / det;
                const glm::vec3 s = (e1 * d2.y - e2 * d1.y) * r, u = (e2 * d1.x - e1 * d2.x) * r;
                for (uint32_t v : {a, b, c}) sdir[v] += s, tdir[v] += u;
            }
        }
        mesh.tangents.resize(n);
        for (size_t i = 0; i < n; ++i) {
            const glm::vec3& nrm = mesh.normals[i];
            glm::vec3 t = sdir[i] - nrm * glm::dot(nrm, sdir[i]);
            const float len = glm::length(t);
            t = len > 1e-12f && std::isfinite(len) ? t / len : anyPerpendicular(nrm);
            const float w = glm::dot(glm::cross(nrm, t), tdir[i]) < 0.0f ? -1.0f : 1.0f;
            mesh.tangents[i] = glm::vec4(t, w);
        }
    }

    // ---- materials and textures ----

    cf::Result<int> materialFor(int gltfMaterial) {
        if (auto it = m_materials.find(gltfMaterial); it != m_materials.end()) return it->second;
        Material m;
        if (gltfMaterial < 0) {
            // The spec's default material: white, metallic 1, roughness 1.
            m.name = "default";
            m.specPower = specPowerFromRoughness(1.0f);
            m.specIntensity = specIntensityFromMetallic(1.0f);
        } else {
            cf::Status s = convertMaterial(static_cast<size_t>(gltfMaterial), m);
            if (!s) return s.error();
        }
        m_scene.materials.push_back(std::move(m));
        const int index = static_cast<int>(m_scene.materials.size() - 1);
        m_materials[gltfMaterial] = index;
        return index;
    }

    cf::Status convertMaterial(size_t mi, Material& m) {
        const tinygltf::Material& g = m_model.materials[mi];
        const std::string path = at("materials", mi);
        const tinygltf::PbrMetallicRoughness& pbr = g.pbrMetallicRoughness;
        m.name = g.name.empty() ? path : g.name;
        if (pbr.baseColorFactor.size() == 4) {
            m.albedo = glm::vec3(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2]);
            m.alpha = static_cast<float>(pbr.baseColorFactor[3]);
        }
        m.specPower = specPowerFromRoughness(static_cast<float>(pbr.roughnessFactor));
        m.specIntensity = specIntensityFromMetallic(static_cast<float>(pbr.metallicFactor));
        if (pbr.metallicRoughnessTexture.index >= 0)
            note(path + ": metallicRoughnessTexture is ignored (the factors alone set specPower and specIntensity)");
        if (g.occlusionTexture.index >= 0) note(path + ": occlusionTexture is ignored (the bake computes occlusion)");
        if (g.extensions.count("KHR_materials_pbrSpecularGlossiness"))
            note(path + ": KHR_materials_pbrSpecularGlossiness is not supported (pbrMetallicRoughness is used)");

        if (pbr.baseColorTexture.index >= 0) {
            cf::Result<int> t = textureFor(pbr.baseColorTexture, true, dot(path, "pbrMetallicRoughness.baseColorTexture"));
            if (!t) return t.error();
            m.albedoTexture = *t;
        }
        if (g.normalTexture.index >= 0) {
            tinygltf::TextureInfo asInfo;
            asInfo.index = g.normalTexture.index;
            asInfo.texCoord = g.normalTexture.texCoord;
            asInfo.extensions = g.normalTexture.extensions;
            cf::Result<int> t = textureFor(asInfo, false, dot(path, "normalTexture"));
            if (!t) return t.error();
            m.normalTexture = *t;
            m.normalScale = static_cast<float>(g.normalTexture.scale);
        }

        // Emissive: Material has no emissive texture, so a texture scales the factor by its mean
        // (linear) colour — the same total emitted light, without the pattern.
        glm::vec3 emissive(0.0f);
        if (g.emissiveFactor.size() == 3) emissive = glm::vec3(g.emissiveFactor[0], g.emissiveFactor[1], g.emissiveFactor[2]);
        if (auto it = g.extensions.find("KHR_materials_emissive_strength"); it != g.extensions.end())
            if (it->second.Has("emissiveStrength") && it->second.Get("emissiveStrength").IsNumber())
                emissive *= static_cast<float>(it->second.Get("emissiveStrength").GetNumberAsDouble());
        if (g.emissiveTexture.index >= 0 && emissive != glm::vec3(0.0f)) {
            cf::Result<int> t = textureFor(g.emissiveTexture, true, dot(path, "emissiveTexture"));
            if (!t) return t.error();
            emissive *= meanLinearColor(m_scene.textures[static_cast<size_t>(*t)]);
            note(path + ": emissiveTexture is approximated by its mean colour");
        }
        m.emissive = emissive;

        if (g.alphaMode == "MASK") {
            m.alphaMask = true;
            m.alphaCutoff = static_cast<float>(g.alphaCutoff);
        } else if (g.alphaMode == "BLEND") {
            // The deferred G-buffer cannot blend: blended surfaces are cut out at half coverage.
            m.alphaMask = true;
            m.alphaCutoff = 0.5f;
            note(path + ": alphaMode BLEND is drawn as MASK with cutoff 0.5");
        } else {
            m.alpha = 1.0f;  // OPAQUE ignores alpha (spec 3.9.4)
        }
        m.doubleSided = g.doubleSided;
        return {};
    }

    static glm::vec3 meanLinearColor(const Texture& t) {
        glm::dvec3 sum(0.0);
        for (uint32_t texel : t.texels) {
            const glm::vec3 c(((texel >> 16) & 0xFF) / 255.0f, ((texel >> 8) & 0xFF) / 255.0f, (texel & 0xFF) / 255.0f);
            sum += glm::dvec3(t.srgb ? glm::vec3(srgbToLinear(c.r), srgbToLinear(c.g), srgbToLinear(c.b)) : c);
        }
        return t.texels.empty() ? glm::vec3(1.0f) : glm::vec3(sum / static_cast<double>(t.texels.size()));
    }

    // The scene texture for a glTF texture used as colour (srgb) or data; decoded once per use.
    cf::Result<int> textureFor(const tinygltf::TextureInfo& info, bool srgb, const std::string& field) {
        const auto ti = static_cast<size_t>(info.index);
        if (info.texCoord != 0) note(field + ": uses TEXCOORD_" + std::to_string(info.texCoord) + "; only TEXCOORD_0 is read");
        if (info.extensions.count("KHR_texture_transform")) note(field + ": KHR_texture_transform is ignored");
        const tinygltf::Texture& tex = m_model.textures[ti];
        if (tex.source < 0)
            return error(at("textures", ti) + ".source", "the texture has no image (extension image formats are not supported)",
                         "unsupported glTF");
        const auto ii = static_cast<size_t>(tex.source);
        const auto key = std::make_pair(ii, srgb);
        if (auto it = m_textures.find(key); it != m_textures.end()) return it->second;
        const tinygltf::Image& image = m_model.images[ii];
        const std::string imagePath = at("images", ii);
        auto bad = [&](const std::string& why) { return error(imagePath, why + " (used by " + field + ")", "cannot load glTF texture"); };
        if (image.image.empty()) return bad("the image has no data");
        if (image.image.size() > static_cast<size_t>(std::numeric_limits<int>::max())) return bad("the image is too large");
        const int size = static_cast<int>(image.image.size());
        int w = 0, h = 0, comp = 0;
        if (!stbi_info_from_memory(image.image.data(), size, &w, &h, &comp))
            return bad(std::string("cannot decode the image: ") + (stbi_failure_reason() ? stbi_failure_reason() : "unknown format"));
        if (w <= 0 || h <= 0 || uint64_t(w) * uint64_t(h) > kMaxImagePixels)
            return bad("image size " + std::to_string(w) + "x" + std::to_string(h) + " is not supported");
        m_texels += uint64_t(w) * uint64_t(h);
        if (m_texels > kMaxSceneTexels)
            return bad("the scene's textures exceed " + std::to_string(kMaxSceneTexels) + " texels (the loader's limit)");
        // stb expands grey, grey+alpha and RGB to RGBA (alpha 255), and 16-bit to 8-bit.
        uint8_t* rgba = stbi_load_from_memory(image.image.data(), size, &w, &h, &comp, 4);
        if (!rgba) return bad(std::string("cannot decode the image: ") + (stbi_failure_reason() ? stbi_failure_reason() : "unknown format"));
        Texture t;
        t.name = !image.name.empty() ? image.name : !image.uri.empty() && image.uri.rfind("data:", 0) != 0 ? image.uri : imagePath;
        t.width = static_cast<uint32_t>(w);
        t.height = static_cast<uint32_t>(h);
        t.srgb = srgb;
        t.texels.resize(size_t{t.width} * t.height);
        for (size_t i = 0; i < t.texels.size(); ++i) t.texels[i] = packArgb(rgba + i * 4);
        stbi_image_free(rgba);
        m_scene.textures.push_back(std::move(t));
        const int index = static_cast<int>(m_scene.textures.size() - 1);
        m_textures[key] = index;
        return index;
    }

    // ---- cameras and lights ----

    cf::Status addCamera(const tinygltf::Node& node, const glm::mat4& world, const std::string& path) {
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

    cf::Status addLight(const tinygltf::Node& node, const glm::mat4& world, const std::string& path) {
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

size_t lightCount(const json& root) {
    if (!root.contains("extensions") || !root["extensions"].contains("KHR_lights_punctual")) return 0;
    const json& l = root["extensions"]["KHR_lights_punctual"];
    return l.contains("lights") ? l["lights"].size() : 0;
}

std::string joinLines(const std::string& text) {
    std::string out;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        std::string line = text.substr(start, end - start);
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
        if (!line.empty()) out += (out.empty() ? "" : "; ") + line;
        start = end + 1;
    }
    return out;
}

}  // namespace

cf::Result<Scene> loadGltf(const std::string& path) {
    GltfLoadReport report;
    return loadGltf(path, report);
}

cf::Result<Scene> loadGltf(const std::string& path, GltfLoadReport& report) {
    report = GltfLoadReport{};
    cf::Result<Source> source = readSource(path);
    if (!source) return source.error();
    const Source& src = *source;
    const char* text = reinterpret_cast<const char*>(src.bytes.data()) + src.jsonOffset;
    if (jsonDepth(text, src.jsonSize) > kMaxJsonDepth)
        return cf::Error{"invalid glTF", path, "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels"};
    json root;
    try {
        root = json::parse(text, text + src.jsonSize);
    } catch (const json::exception& e) {
        // nlohmann quotes the offending bytes, which in a binary or mangled file may not be text.
        std::string why = e.what();
        if (why.rfind("[json.exception.", 0) == 0 && why.find("] ") != std::string::npos) why = why.substr(why.find("] ") + 2);
        for (char& c : why)
            if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) c = '?';
        return cf::Error{"not a glTF file", path, "JSON " + why};
    }
    size_t binChunk = 0;
    if (src.binary && 20 + src.jsonSize + 8 <= src.bytes.size() && readU32(src.bytes, 20 + src.jsonSize + 4) == kGlbChunkBin)
        binChunk = readU32(src.bytes, 20 + src.jsonSize);
    std::filesystem::path baseDir = std::filesystem::path(path).parent_path();
    if (cf::Status s = SchemaCheck(path, baseDir, src.binary, binChunk).run(root); !s) return s.error();

    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(keepEncodedImage, nullptr);
    tinygltf::Model model;
    std::string err, warn;
    bool loaded = false;
    const std::string base = baseDir.string();
    try {
        loaded = src.binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, src.bytes.data(),
                                                          static_cast<unsigned int>(src.bytes.size()), base)
                            : loader.LoadASCIIFromString(&model, &err, &warn, text, static_cast<unsigned int>(src.jsonSize), base);
    } catch (const std::exception& e) {
        loaded = false;
        err += e.what();
    }
    if (!loaded || !err.empty()) return cf::Error{"cannot load glTF", path, err.empty() ? "tinygltf failed" : joinLines(err)};
    if (!warn.empty()) return cf::Error{"cannot load glTF", path, joinLines(warn)};
    // The builder indexes tinygltf's arrays with the indices SchemaCheck verified against the JSON;
    // make sure both saw the same arrays.
    const auto size = [&](const char* key) { return root.contains(key) ? root[key].size() : size_t{0}; };
    if (model.nodes.size() != size("nodes") || model.meshes.size() != size("meshes") ||
        model.accessors.size() != size("accessors") || model.bufferViews.size() != size("bufferViews") ||
        model.buffers.size() != size("buffers") || model.materials.size() != size("materials") ||
        model.textures.size() != size("textures") || model.images.size() != size("images") ||
        model.cameras.size() != size("cameras") || model.scenes.size() != size("scenes") ||
        model.lights.size() != lightCount(root))
        return cf::Error{"cannot load glTF", path, "tinygltf read a different structure than the JSON holds"};

    cf::Result<Scene> scene = SceneBuilder(path, model, report).build();
    if (scene) scene->source = path;
    return scene;
}

cf::Result<size_t> selectCamera(const Scene& scene, const std::string& nameOrIndex) {
    auto usage = [&](const std::string& why) { return cf::Error{"no such camera", "--camera " + nameOrIndex, why, ExitCode::kUsage}; };
    if (scene.cameras.empty()) return usage("the scene has no cameras (leave out --camera to use a framing camera)");
    if (!nameOrIndex.empty() && std::all_of(nameOrIndex.begin(), nameOrIndex.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        if (nameOrIndex.size() < 10) {
            const size_t index = std::stoul(nameOrIndex);
            if (index < scene.cameras.size()) return index;
        }
    } else {
        for (size_t i = 0; i < scene.cameras.size(); ++i)
            if (scene.cameras[i].name == nameOrIndex) return i;
    }
    std::string names;
    for (size_t i = 0; i < scene.cameras.size(); ++i)
        names += (i ? ", " : "") + std::to_string(i) + " '" + scene.cameras[i].name + "'";
    return usage("the scene has " + plural(scene.cameras.size(), "camera") + ": " + names);
}

}  // namespace cf::render
