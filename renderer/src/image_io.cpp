#include "renderer/image_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <random>
#include <set>
#include <system_error>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>
#include <stb/stb_image_write.h>

namespace cf::render {
namespace {

std::string systemReason(int err) { return std::error_code(err, std::generic_category()).message(); }

// The temporary sits beside the destination (rename(2) is atomic only within one file system),
// hidden, with a random suffix so concurrent writers of the same path never share one.
std::string temporaryPathFor(const std::string& path, std::random_device& random) {
    const std::filesystem::path p(path);
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, ".tmp-%08x%08x", random(), random());
    return (p.parent_path() / ("." + p.filename().string() + suffix)).string();
}

cf::Status writeAtomic(const std::string& path, std::span<const uint8_t> bytes, const std::string& what) {
    auto fail = [&](const std::string& why) { return cf::Error{what, path, why}; };
    if (path.empty()) return fail("the path is empty");
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return fail("it is a directory");

    std::random_device random;
    std::string tmp;
    int fd = -1;
    for (int attempt = 0; attempt < 16 && fd < 0; ++attempt) {
        tmp = temporaryPathFor(path, random);
        fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd < 0 && errno != EEXIST) return fail(systemReason(errno));
    }
    if (fd < 0) return fail("cannot create a unique temporary file next to it");

    auto abandon = [&](int err) {
        ::close(fd);
        ::unlink(tmp.c_str());
        return fail(systemReason(err));
    };
    size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            return abandon(errno);
        }
        done += static_cast<size_t>(n);
    }
    // fsync before the rename: otherwise a crash could leave the new name pointing at an empty file.
    if (::fsync(fd) != 0) return abandon(errno);
    if (::close(fd) != 0) {
        const int err = errno;
        ::unlink(tmp.c_str());
        return fail(systemReason(err));
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        ::unlink(tmp.c_str());
        return fail(systemReason(err));
    }
    return {};
}

// Checks width/height and the pixel count of a buffer of `perPixel` values per pixel.
cf::Status checkSize(const std::string& path, const std::string& what, uint32_t width, uint32_t height, size_t values,
                     size_t perPixel, const char* unit) {
    if (width == 0 || height == 0)
        return cf::Error{what, path, "image size " + std::to_string(width) + "x" + std::to_string(height) + " is empty"};
    // stb and OpenEXR take int sizes and int strides.
    if (uint64_t{width} * perPixel * 4 > uint64_t{std::numeric_limits<int>::max()} ||
        height > uint32_t{std::numeric_limits<int>::max()})
        return cf::Error{what, path, "image size " + std::to_string(width) + "x" + std::to_string(height) + " is too large"};
    const uint64_t expected = uint64_t{width} * height * perPixel;
    if (values != expected)
        return cf::Error{what, path,
                         "pixel data has " + std::to_string(values) + " " + unit + ", expected " + std::to_string(width) +
                             "x" + std::to_string(height) + "x" + std::to_string(perPixel) + " = " +
                             std::to_string(expected)};
    return {};
}

// OpenEXR writes through an OStream; this one keeps the file in memory so the bytes can then be
// written atomically like every other output.
class MemoryOStream final : public Imf::OStream {
public:
    MemoryOStream() : Imf::OStream("<memory>") {}
    void write(const char c[], int n) override {
        const size_t end = m_pos + static_cast<size_t>(n);
        if (end > m_bytes.size()) m_bytes.resize(end);
        std::memcpy(m_bytes.data() + m_pos, c, static_cast<size_t>(n));
        m_pos = end;
    }
    uint64_t tellp() override { return m_pos; }
    void seekp(uint64_t pos) override { m_pos = pos; }
    const std::vector<uint8_t>& bytes() const { return m_bytes; }

private:
    std::vector<uint8_t> m_bytes;
    size_t m_pos = 0;
};

}  // namespace

cf::Status writeFileAtomic(const std::string& path, std::span<const uint8_t> bytes) {
    return writeAtomic(path, bytes, "cannot write file");
}

cf::Status writePng(const std::string& path, uint32_t width, uint32_t height, std::span<const uint8_t> rgba8) {
    const std::string what = "cannot write PNG";
    if (cf::Status s = checkSize(path, what, width, height, rgba8.size(), 4, "bytes"); !s) return s;
    std::vector<uint8_t> encoded;
    auto append = [](void* context, void* data, int size) {
        auto* out = static_cast<std::vector<uint8_t>*>(context);
        const auto* p = static_cast<const uint8_t*>(data);
        out->insert(out->end(), p, p + size);
    };
    if (!stbi_write_png_to_func(append, &encoded, static_cast<int>(width), static_cast<int>(height), 4, rgba8.data(),
                                static_cast<int>(width * 4)))
        return cf::Error{what, path, "PNG encoding failed"};
    return writeAtomic(path, encoded, what);
}

cf::Status writeExrRgbaHalf(const std::string& path, uint32_t width, uint32_t height, std::span<const float> rgba) {
    if (cf::Status s = checkSize(path, "cannot write EXR", width, height, rgba.size(), 4, "floats"); !s) return s;
    const size_t pixels = size_t{width} * height;
    std::vector<ExrChannel> channels(4);
    const char* names[4] = {"R", "G", "B", "A"};
    for (size_t c = 0; c < 4; ++c) {
        channels[c].name = names[c];
        channels[c].half = true;
        channels[c].data.resize(pixels);
        for (size_t i = 0; i < pixels; ++i) channels[c].data[i] = rgba[i * 4 + c];
    }
    return writeExrChannels(path, width, height, channels);
}

cf::Status writeExrChannels(const std::string& path, uint32_t width, uint32_t height,
                            const std::vector<ExrChannel>& channels) {
    const std::string what = "cannot write EXR";
    if (channels.empty()) return cf::Error{what, path, "no channels"};
    std::set<std::string> names;
    for (const ExrChannel& ch : channels) {
        if (ch.name.empty()) return cf::Error{what, path, "a channel has an empty name"};
        if (!names.insert(ch.name).second) return cf::Error{what, path, "channel '" + ch.name + "' appears twice"};
        if (cf::Status s = checkSize(path, what + " channel '" + ch.name + "'", width, height, ch.data.size(), 1, "values");
            !s)
            return s;
    }

    const size_t pixels = size_t{width} * height;
    // HALF channels need their own storage in the frame buffer's format.
    std::vector<std::vector<Imath::half>> halves(channels.size());
    MemoryOStream stream;
    try {
        Imf::Header header(static_cast<int>(width), static_cast<int>(height));
        header.compression() = Imf::ZIP_COMPRESSION;
        Imf::FrameBuffer frame;
        for (size_t c = 0; c < channels.size(); ++c) {
            const ExrChannel& ch = channels[c];
            if (ch.half) {
                header.channels().insert(ch.name, Imf::Channel(Imf::HALF));
                halves[c].resize(pixels);
                for (size_t i = 0; i < pixels; ++i) halves[c][i] = Imath::half(ch.data[i]);
                frame.insert(ch.name, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves[c].data()), sizeof(Imath::half),
                                                 sizeof(Imath::half) * width));
            } else {
                header.channels().insert(ch.name, Imf::Channel(Imf::FLOAT));
                // OpenEXR's Slice takes a non-const base pointer but only reads through it when writing.
                frame.insert(ch.name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(ch.data.data())),
                                                 sizeof(float), sizeof(float) * width));
            }
        }
        // The OutputFile writes its line-offset table when destroyed: scope it before taking the bytes.
        Imf::OutputFile file(stream, header);
        file.setFrameBuffer(frame);
        file.writePixels(static_cast<int>(height));
    } catch (const std::exception& e) {
        return cf::Error{what, path, e.what()};
    }
    return writeAtomic(path, stream.bytes(), what);
}

}  // namespace cf::render
