// glTF 2.0 → Scene. Three stages, each trusting only what the previous one proved:
//
//   1. readSource (gltf_source.cpp): the file's bytes; a GLB's header and chunks are checked here.
//   2. checkSchema (gltf_schema.cpp): the JSON (parsed separately with nlohmann) against the parts
//      of the glTF schema the loader relies on — types, required properties, value ranges, every
//      index reference, external files present. tinygltf accepts wrongly-typed files silently and
//      indexes buffers with unchecked offsets, so nothing reaches it before this passes.
//   3. tinygltf parses the file (buffers, data URIs; images are kept encoded), then SceneBuilder
//      (gltf_scene.h; gltf_scene.cpp, gltf_accessors.cpp, gltf_meshes.cpp, gltf_materials.cpp)
//      walks the node graph and decodes what the scene uses: accessor byte ranges, index values
//      and NaN/Inf are checked as the data is read.
//
// This file runs the stages in order (loadGltf) and holds the material and light mapping shared
// with the exporter. Every failure is a cf::Error{what, "<file>: <field path>", why, kBadInput}.
#include "renderer/gltf.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "gltf_internal.h"
#include "gltf_scene.h"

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

using gltf::checkSchema;
using gltf::json;
using gltf::jsonDepth;
using gltf::kGlbChunkBin;
using gltf::kMaxJsonDepth;
using gltf::plural;
using gltf::readSource;
using gltf::readU32;
using gltf::SceneBuilder;
using gltf::Source;

// tinygltf calls this for every image: keep the encoded bytes; the builder decodes only the
// images materials use, and reports a failure against the image's field path.
bool keepEncodedImage(tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                      int size, void*) {
    image->image.assign(bytes, bytes + std::max(size, 0));
    image->as_is = true;
    return true;
}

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
    if (cf::Status s = checkSchema(root, path, baseDir, src.binary, binChunk); !s) return s.error();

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
