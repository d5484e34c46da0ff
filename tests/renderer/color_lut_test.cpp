// The .cube parser (renderer/color_lut.h): the format, and bad files — a .cube LUT is untrusted
// input, so each is an error naming the file, the line and the reason (exit 3), never a crash; a
// path that is not a regular file is refused before anything is read (a FIFO would block).
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "renderer/color_lut.h"
#include "support/cube_text.h"

namespace cf::render {
namespace {

using testing::cubeText;

TEST(CubeLut, ParsesTheFormat) {
    auto lut = parseCubeLut("TITLE \"warm\"\r\nDOMAIN_MIN 0 0 0\nDOMAIN_MAX 1 1 1\nLUT_3D_SIZE 2\n"
                            "0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n",
                            "t.cube");
    ASSERT_TRUE(lut) << lut.error().message();
    EXPECT_EQ(lut->title, "warm");
    EXPECT_EQ(lut->size, 2u);
    EXPECT_EQ(lut->at(1, 0, 0)[0], 1.0f);
    EXPECT_EQ(lut->at(0, 1, 1)[2], 1.0f);
    EXPECT_EQ(lut->at(0, 1, 1)[0], 0.0f);
    auto ranged = parseCubeLut("LUT_3D_INPUT_RANGE -1 2\n" + cubeText(2, [](float r, float g, float b, float* o) { o[0] = r, o[1] = g, o[2] = b; }),
                               "r.cube");
    ASSERT_TRUE(ranged) << ranged.error().message();
    EXPECT_EQ(ranged->domainMin[1], -1.0f);
    EXPECT_EQ(ranged->domainMax[2], 2.0f);
}

TEST(CubeLut, RejectsBadFilesNamingTheLine) {
    const std::string good = cubeText(3, [](float r, float g, float b, float* o) { o[0] = r, o[1] = g, o[2] = b; });
    struct Case {
        std::string text, expect;
    } cases[] = {
        {good.substr(0, good.rfind('\n', good.size() - 2) + 1), "26 data lines where LUT_3D_SIZE 3 needs 27"},  // truncated
        {good + "0 0 0\n", "more than 27 data lines"},                                     // one too many
        {"LUT_3D_SIZE 2\n0 0 0\n0 abc 0\n", "'abc' is not a finite number"},
        {"LUT_3D_SIZE 2\n0 0 0\n0 nan 0\n", "'nan' is not a finite number"},
        {"LUT_3D_SIZE 2\n0 0 0\n0 1e999 0\n", "'1e999' is not a finite number"},
        {"LUT_3D_SIZE 2\n0 0\n", "three numbers"},
        {"LUT_3D_SIZE 1\n0 0 0\n", "outside 2"},
        {"LUT_3D_SIZE 65\n", "outside 2"},
        {"LUT_3D_SIZE 2.5\n", "whole number"},
        {"0 0 0\n", "before LUT_3D_SIZE"},
        {"LUT_1D_SIZE 16\n", "1D tables"},
        {"FROB 1\n", "unknown keyword"},
        {"TITLE \"x\"\n", "no LUT_3D_SIZE"},
        {"DOMAIN_MIN 1 0 0\nDOMAIN_MAX 0 1 1\n" + good, "DOMAIN_MIN must be below DOMAIN_MAX"},
        {"DOMAIN_MIN 0 0 0\nDOMAIN_MAX 1e-40 1e-40 1e-40\n" + good, "DOMAIN_MIN must be below DOMAIN_MAX"},  // 1 / range: infinite
        {"LUT_3D_SIZE 2\n0 0 0\n100000 0 0\n", "outside FP16's range"},
    };
    for (const Case& c : cases) {
        auto lut = parseCubeLut(c.text, "bad.cube");
        ASSERT_FALSE(lut) << c.text.substr(0, 60);
        EXPECT_EQ(lut.error().code, ExitCode::kBadInput);
        EXPECT_NE(lut.error().message().find("bad.cube"), std::string::npos) << lut.error().message();
        EXPECT_NE(lut.error().message().find(c.expect), std::string::npos) << lut.error().message();
    }
    // The line number of the bad one.
    auto lut = parseCubeLut("LUT_3D_SIZE 2\n\n0 0 0\n0 x 0\n", "bad.cube");
    ASSERT_FALSE(lut);
    EXPECT_NE(lut.error().message().find("bad.cube:4"), std::string::npos) << lut.error().message();
    auto missing = loadCubeLut("/nonexistent/none.cube");
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().code, ExitCode::kBadInput);
}

TEST(CubeLut, RefusesWhatIsNotARegularFileBeforeReadingIt) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("cellframe_lut_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    auto isDir = loadCubeLut(dir.string());
    ASSERT_FALSE(isDir);
    EXPECT_EQ(isDir.error().code, ExitCode::kBadInput);
    EXPECT_NE(isDir.error().message().find("not a regular file"), std::string::npos) << isDir.error().message();
    // A FIFO: opening it for reading would block until a writer came; it is refused at once.
    const std::string fifo = (dir / "lut.cube").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    auto isFifo = loadCubeLut(fifo);
    ASSERT_FALSE(isFifo);
    EXPECT_NE(isFifo.error().message().find("not a regular file"), std::string::npos) << isFifo.error().message();
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cf::render
