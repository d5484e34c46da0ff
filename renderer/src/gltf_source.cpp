// Stage 1 of the glTF loader (gltf_loader.cpp): the file's bytes. Trusts nothing: the path may
// not exist or be a directory, the file may be empty, truncated or larger than tinygltf's 32-bit
// sizes. For a GLB it proves the 12-byte header and the chunk headers: version 2, the JSON chunk
// first, every chunk length inside the file, BIN aligned to 4. Afterwards the JSON text is
// bytes[jsonOffset, jsonOffset + jsonSize) and lies inside the file; nothing about its content is
// known yet (that is stage 2's, gltf_schema.cpp).
//
// Every failure is a cf::Error{what, "<file>", why}.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <system_error>

#include "gltf_internal.h"

namespace cf::render::gltf {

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

}  // namespace cf::render::gltf
