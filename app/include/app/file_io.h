// Reading input files for the command line, with errors that say what, where and why.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/error.h"

namespace cf::app {

cf::Result<std::vector<uint8_t>> readFileBytes(const std::string& path);

// A raw RSX word file: little-endian 32-bit words. `trailingBytes` counts bytes after the last
// whole word (they are not a word; the caller decides what to do with them).
struct RawWords {
    std::vector<uint32_t> words;
    size_t trailingBytes = 0;
};
cf::Result<RawWords> readRawWords(const std::string& path);

}  // namespace cf::app
