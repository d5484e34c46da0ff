// What the glTF loader's stages share (gltf_loader.cpp describes the stages): the JSON type,
// the GLB constants and the loader's budgets, the field-path helpers every error message is
// built with ("<file>: <field path>"), and the entry point of each stage:
//
//   1. readSource (gltf_source.cpp): trusts nothing; proves the file is readable and, for a GLB,
//      that its header and chunk lengths fit the file.
//   2. checkSchema (gltf_schema.cpp): trusts stage 1's JSON range; proves the JSON against the
//      parts of the schema the loader relies on, so tinygltf never sees a file that fails it.
//   3. SceneBuilder (gltf_scene.h): trusts stage 2's types and index references; checks byte
//      ranges, index values and NaN/Inf as it decodes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "common/error.h"

namespace cf::render::gltf {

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

inline std::string at(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }
inline std::string dot(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

inline std::string plural(size_t n, const char* noun) {
    return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

inline std::string formatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

inline int componentSize(int64_t componentType) {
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

// ---- 1. The file (gltf_source.cpp) -----------------------------------------------------------

struct Source {
    std::vector<uint8_t> bytes;
    bool binary = false;
    size_t jsonOffset = 0, jsonSize = 0;  // the JSON text (the whole file, or the GLB's JSON chunk)
};

uint32_t readU32(const std::vector<uint8_t>& b, size_t offset);
cf::Result<Source> readSource(const std::string& path);
// Nesting depth of JSON text, counted without recursion (strings skipped).
size_t jsonDepth(const char* text, size_t size);

// ---- 2. The schema check (gltf_schema.cpp) ---------------------------------------------------

// The first schema violation in `root` as "<file>: <field path>", or success. binChunkBytes is
// the size of the GLB's BIN chunk (0 for a .gltf or a GLB without one).
cf::Status checkSchema(const json& root, const std::string& file, const std::filesystem::path& baseDir, bool binary,
                       size_t binChunkBytes);

}  // namespace cf::render::gltf
