#include "app/file_io.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>
#include <filesystem>

namespace cf::app {

cf::Result<std::vector<uint8_t>> readFileBytes(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return Error{"cannot read file", path, "it is a directory"};
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{"cannot read file", path, std::strerror(errno)};
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) return Error{"cannot read file", path, std::strerror(errno)};
    return bytes;
}

cf::Result<RawWords> readRawWords(const std::string& path) {
    auto bytes = readFileBytes(path);
    if (!bytes) return bytes.error();
    const std::vector<uint8_t>& b = *bytes;
    if (b.size() < 4) {
        return Error{"not a raw RSX word file", path,
                     b.empty() ? "file is empty" : "file is shorter than one 32-bit word (" + std::to_string(b.size()) + " bytes)"};
    }
    RawWords r;
    r.words.resize(b.size() / 4);
    for (size_t i = 0; i < r.words.size(); ++i) {
        r.words[i] = uint32_t{b[4 * i]} | uint32_t{b[4 * i + 1]} << 8 | uint32_t{b[4 * i + 2]} << 16 |
                     uint32_t{b[4 * i + 3]} << 24;
    }
    r.trailingBytes = b.size() % 4;
    return r;
}

}  // namespace cf::app
