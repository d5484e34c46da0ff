// Image output: the PNG (tone-mapped LDR final), the HDR final as half-float RGBA EXR, and the
// G-buffer as one EXR with named channels (DESIGN.md "Outputs people expect").
//
// Every writer is atomic: the bytes go to a temporary file in the destination's directory which
// is then rename(2)d over the destination, so a failed or interrupted write never leaves a
// half-written or corrupted file behind, and an existing file is replaced only by a complete one.
// Row 0 of every image is the top row.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/error.h"

namespace cf::render {

// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename). The
// new file gets the usual 0666 & ~umask permissions. Errors name `path` and the system's reason.
cf::Status writeFileAtomic(const std::string& path, std::span<const uint8_t> bytes);

// 8-bit RGBA PNG; `rgba8` holds width * height * 4 bytes, row-major, row 0 at the top.
cf::Status writePng(const std::string& path, uint32_t width, uint32_t height, std::span<const uint8_t> rgba8);

// HDR RGBA as half floats (channels R, G, B, A), ZIP compression; `rgba` holds
// width * height * 4 floats, row-major, row 0 at the top.
cf::Status writeExrRgbaHalf(const std::string& path, uint32_t width, uint32_t height, std::span<const float> rgba);

// One named channel of a multi-channel EXR: width * height values, row-major, row 0 at the top,
// stored as FLOAT or (half = true) HALF.
struct ExrChannel {
    std::string name;  // e.g. "depth", "accum.R", "normal.X"
    std::vector<float> data;
    bool half = false;
};

// One single-part, scanline, ZIP-compressed EXR holding every channel. OpenEXR stores channels
// sorted by name; readers find them by name. Names must be non-empty and unique.
cf::Status writeExrChannels(const std::string& path, uint32_t width, uint32_t height,
                            const std::vector<ExrChannel>& channels);

}  // namespace cf::render
