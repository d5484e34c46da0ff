// Image output: every writer's file read back by an independent reader (stb_image for PNG,
// OpenEXR's own readers for EXR), and the atomic-write guarantee under real I/O failures.
#include "renderer/image_io.h"

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <gtest/gtest.h>
#include <stb/stb_image.h>

namespace cf::render {
namespace {

namespace fs = std::filesystem;

class ImageIoTest : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        m_dir = fs::temp_directory_path() / ("cellframe_image_io_" + std::to_string(::getpid()) + "_" + info->name());
        fs::remove_all(m_dir);
        fs::create_directories(m_dir);
    }
    void TearDown() override { fs::remove_all(m_dir); }

    std::string path(const std::string& name) const { return (m_dir / name).string(); }

    static std::string contents(const std::string& p) {
        std::ifstream f(p, std::ios::binary);
        return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
    }
    static void writeText(const std::string& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

    // Only the destination itself: a failed write must not leave its temporary behind.
    size_t filesInDir() const { return static_cast<size_t>(std::distance(fs::directory_iterator(m_dir), fs::directory_iterator())); }

    fs::path m_dir;
};

TEST_F(ImageIoTest, PngReadsBackExactlyWithRowZeroAtTheTop) {
    const uint32_t w = 5, h = 3;
    std::vector<uint8_t> rgba(w * h * 4);
    for (uint32_t y = 0; y < h; ++y)
        for (uint32_t x = 0; x < w; ++x) {
            uint8_t* p = &rgba[(y * w + x) * 4];
            p[0] = static_cast<uint8_t>(x * 50), p[1] = static_cast<uint8_t>(y * 100), p[2] = 7, p[3] = static_cast<uint8_t>(255 - x);
        }
    ASSERT_TRUE(writePng(path("a.png"), w, h, rgba));
    int rw = 0, rh = 0, n = 0;
    uint8_t* back = stbi_load(path("a.png").c_str(), &rw, &rh, &n, 4);
    ASSERT_NE(back, nullptr);
    EXPECT_EQ(rw, 5);
    EXPECT_EQ(rh, 3);
    EXPECT_EQ(std::vector<uint8_t>(back, back + w * h * 4), rgba);
    EXPECT_EQ(back[(2 * w + 0) * 4 + 1], 200);  // row 2 is the bottom row
    stbi_image_free(back);
    EXPECT_EQ(filesInDir(), 1u);
}

TEST_F(ImageIoTest, ExrRgbaHalfReadsBackAsHalfRgba) {
    const uint32_t w = 4, h = 2;
    std::vector<float> rgba(w * h * 4);
    for (size_t i = 0; i < rgba.size(); ++i) rgba[i] = 0.25f * static_cast<float>(i) - 3.0f;  // exact in half
    rgba[5] = 1000.5f;  // rounds in half (11-bit mantissa): 1000.5 → 1000 or 1001
    ASSERT_TRUE(writeExrRgbaHalf(path("hdr.exr"), w, h, rgba));

    Imf::RgbaInputFile in(path("hdr.exr").c_str());
    const Imath::Box2i dw = in.dataWindow();
    ASSERT_EQ(dw.max.x - dw.min.x + 1, 4);
    ASSERT_EQ(dw.max.y - dw.min.y + 1, 2);
    EXPECT_EQ(in.header().compression(), Imf::ZIP_COMPRESSION);
    for (const char* c : {"R", "G", "B", "A"}) {
        const Imf::Channel* ch = in.header().channels().findChannel(c);
        ASSERT_NE(ch, nullptr) << c;
        EXPECT_EQ(ch->type, Imf::HALF) << c;
    }
    std::vector<Imf::Rgba> pixels(w * h);
    in.setFrameBuffer(pixels.data(), 1, w);
    in.readPixels(dw.min.y, dw.max.y);
    for (size_t i = 0; i < pixels.size(); ++i) {
        const float expect[4] = {rgba[i * 4], rgba[i * 4 + 1], rgba[i * 4 + 2], rgba[i * 4 + 3]};
        const float got[4] = {pixels[i].r, pixels[i].g, pixels[i].b, pixels[i].a};
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[c], expect[c], std::fabs(expect[c]) * 1e-3f) << "pixel " << i << " channel " << c;
    }
    EXPECT_FLOAT_EQ(pixels[0].r, -3.0f);  // row 0, the top, first
}

TEST_F(ImageIoTest, ExrChannelsKeepNamesTypesAndValues) {
    const uint32_t w = 3, h = 4;
    const std::vector<std::string> names = {"depth", "stencil", "accum.R", "accum.G", "accum.B", "accum.intensity",
                                            "normal.X", "normal.Y", "motion.X", "motion.Y", "spec.power",
                                            "spec.intensity", "albedo.R", "albedo.G", "albedo.B", "sun.occlusion"};
    std::vector<ExrChannel> channels;
    for (size_t c = 0; c < names.size(); ++c) {
        ExrChannel ch{names[c], std::vector<float>(w * h), names[c] != "depth" && names[c] != "stencil"};
        for (uint32_t y = 0; y < h; ++y)
            for (uint32_t x = 0; x < w; ++x) ch.data[y * w + x] = static_cast<float>(c) + 0.125f * y + 0.5f * x;
        channels.push_back(std::move(ch));
    }
    channels[0].data[0] = 0.123456789f;  // FLOAT keeps every bit
    ASSERT_TRUE(writeExrChannels(path("gbuffer.exr"), w, h, channels));

    Imf::InputFile in(path("gbuffer.exr").c_str());
    EXPECT_EQ(in.header().compression(), Imf::ZIP_COMPRESSION);
    size_t count = 0;
    for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it) ++count;
    EXPECT_EQ(count, names.size());
    std::vector<std::vector<float>> back(channels.size(), std::vector<float>(w * h, -1.0f));
    Imf::FrameBuffer fb;
    for (size_t c = 0; c < channels.size(); ++c) {
        const Imf::Channel* ch = in.header().channels().findChannel(names[c]);
        ASSERT_NE(ch, nullptr) << names[c];
        EXPECT_EQ(ch->type, channels[c].half ? Imf::HALF : Imf::FLOAT) << names[c];
        // Read every channel as FLOAT: OpenEXR converts HALF on the way.
        fb.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(back[c].data()), sizeof(float), sizeof(float) * w));
    }
    in.setFrameBuffer(fb);
    in.readPixels(0, static_cast<int>(h) - 1);
    for (size_t c = 0; c < channels.size(); ++c)
        for (size_t i = 0; i < w * h; ++i) {
            if (channels[c].half) {
                EXPECT_EQ(back[c][i], static_cast<float>(Imath::half(channels[c].data[i]))) << names[c] << " " << i;
            } else {
                EXPECT_EQ(back[c][i], channels[c].data[i]) << names[c] << " " << i;
            }
        }
    EXPECT_EQ(back[0][0], 0.123456789f);
    EXPECT_EQ(back[2][w * 3], 2.0f + 0.375f);  // accum.R, row 3 (the bottom), x 0
}

TEST_F(ImageIoTest, BadSizesAreErrorsNamingThePathAndLeaveTheOldFile) {
    writeText(path("old.png"), "previous");
    const std::vector<uint8_t> tooFew(10);
    cf::Status s = writePng(path("old.png"), 2, 2, tooFew);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().where, path("old.png"));
    EXPECT_NE(s.error().why.find("expected 2x2x4 = 16"), std::string::npos) << s.error().why;
    EXPECT_FALSE(writePng(path("old.png"), 0, 4, {}));
    EXPECT_FALSE(writeExrRgbaHalf(path("old.png"), 1, 1, std::vector<float>(3)));
    EXPECT_FALSE(writeExrChannels(path("old.png"), 1, 1, {}));
    EXPECT_FALSE(writeExrChannels(path("old.png"), 1, 1, {{"a", {1.0f}, false}, {"a", {2.0f}, false}}));
    EXPECT_FALSE(writeExrChannels(path("old.png"), 2, 1, {{"a", {1.0f}, false}}));
    EXPECT_FALSE(writeExrChannels(path("old.png"), 1, 1, {{"", {1.0f}, false}}));
    EXPECT_EQ(contents(path("old.png")), "previous");
    EXPECT_EQ(filesInDir(), 1u);
}

TEST_F(ImageIoTest, UnwritablePlacesAreErrorsNamingThePath) {
    const std::vector<uint8_t> pixel = {1, 2, 3, 4};
    const std::string missingDir = path("no-such-dir/out.png");
    cf::Status s = writePng(missingDir, 1, 1, pixel);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().where, missingDir);
    EXPECT_EQ(s.error().what, "cannot write PNG");
    EXPECT_NE(s.error().why.find("No such file or directory"), std::string::npos) << s.error().why;

    // The destination is a directory: refused, the directory untouched, no temporary left.
    fs::create_directory(path("taken.exr"));
    cf::Status e = writeExrChannels(path("taken.exr"), 1, 1, {{"depth", {0.5f}, false}});
    ASSERT_FALSE(e);
    EXPECT_EQ(e.error().where, path("taken.exr"));
    EXPECT_TRUE(fs::is_directory(path("taken.exr")));
    EXPECT_EQ(filesInDir(), 1u);
}

// A write that fails half-way (the file-size limit makes write(2) fail with EFBIG, even for
// root): the error names the path, the old file keeps every byte, and no temporary remains.
TEST_F(ImageIoTest, AFailedWriteLeavesTheExistingFileUntouched) {
    const std::string target = path("frame.png");
    writeText(target, "the previous frame");
    const uint32_t w = 256, h = 256;
    std::vector<uint8_t> noise(w * h * 4);
    std::mt19937 rng(42);
    for (uint8_t& b : noise) b = static_cast<uint8_t>(rng());  // incompressible: the PNG is ~256 KiB

    rlimit old{};
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
    rlimit small = old;
    small.rlim_cur = 4096;
    auto* previousHandler = std::signal(SIGXFSZ, SIG_IGN);
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
    cf::Status png = writePng(target, w, h, noise);
    std::vector<float> hdr(w * h * 4);
    for (size_t i = 0; i < hdr.size(); ++i) hdr[i] = static_cast<float>(rng()) / 1000.0f;
    cf::Status exr = writeExrRgbaHalf(target, w, h, hdr);
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, previousHandler);

    ASSERT_FALSE(png);
    EXPECT_EQ(png.error().where, target);
    EXPECT_NE(png.error().why.find("large"), std::string::npos) << png.error().why;  // "File too large"
    ASSERT_FALSE(exr);
    EXPECT_EQ(exr.error().where, target);
    EXPECT_EQ(contents(target), "the previous frame");
    EXPECT_EQ(filesInDir(), 1u);

    // And with the limit lifted the same write replaces the file whole.
    ASSERT_TRUE(writePng(target, w, h, noise));
    int rw = 0, rh = 0, n = 0;
    uint8_t* back = stbi_load(target.c_str(), &rw, &rh, &n, 4);
    ASSERT_NE(back, nullptr);
    EXPECT_EQ(std::vector<uint8_t>(back, back + noise.size()), noise);
    stbi_image_free(back);
    EXPECT_EQ(filesInDir(), 1u);
}

TEST_F(ImageIoTest, WriteFileAtomicReplacesContentsAndKeepsUsualPermissions) {
    const std::string target = path("data.bin");
    writeText(target, "old old old old");
    const std::vector<uint8_t> bytes = {'n', 'e', 'w'};
    ASSERT_TRUE(writeFileAtomic(target, bytes));
    EXPECT_EQ(contents(target), "new");
    // 0666 & ~umask, like any file the user creates (not mkstemp's 0600).
    const mode_t mask = ::umask(0);
    ::umask(mask);
    const auto expected = static_cast<fs::perms>(0666 & ~mask);
    EXPECT_EQ(fs::status(target).permissions(), expected);
    EXPECT_EQ(filesInDir(), 1u);
}

}  // namespace
}  // namespace cf::render
