#include "app/disasm_command.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "app/file_io.h"

namespace {

std::string writeTemp(const std::string& name, const std::string& bytes) {
    const auto dir = std::filesystem::temp_directory_path() / "cellframe_app_test";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

}  // namespace

TEST(RawWords, AreLittleEndian) {
    const std::string path = writeTemp("le.bin", std::string("\x84\x03\x04\x00\x00\x00\x80\x3e", 8));
    auto r = cf::app::readRawWords(path);
    ASSERT_TRUE(r.ok()) << r.error().message();
    ASSERT_EQ(r->words.size(), 2u);
    EXPECT_EQ(r->words[0], 0x00040384u);
    EXPECT_EQ(r->words[1], 0x3E800000u);
}

TEST(DisasmCommand, ListsARawFile) {
    const std::string path = writeTemp("db.bin", std::string("\x84\x03\x04\x00\x00\x00\x80\x3e", 8));
    std::ostringstream out;
    ASSERT_TRUE(cf::app::runDisasm({path, true}, out).ok());
    EXPECT_EQ(out.str(), "00000000  00040384 3e800000  NV4097_SET_DEPTH_BOUNDS_MIN 0.25\n");
}

TEST(DisasmCommand, EmptyAndShortFilesAreBadInput) {
    std::ostringstream out;
    for (const std::string& bytes : {std::string(), std::string("\x01\x02", 2)}) {
        cf::Status s = cf::app::runDisasm({writeTemp("short.bin", bytes), true}, out);
        ASSERT_FALSE(s.ok());
        EXPECT_EQ(s.error().code, cf::ExitCode::kBadInput);
        EXPECT_NE(s.error().message().find("short.bin"), std::string::npos);
    }
    EXPECT_TRUE(out.str().empty());
}

TEST(DisasmCommand, TrailingBytesAreFlaggedNotFatal) {
    const std::string path = writeTemp("trail.bin", std::string("\x00\x00\x02\x00\xAA", 5));
    std::ostringstream out;
    ASSERT_TRUE(cf::app::runDisasm({path, true}, out).ok());
    EXPECT_NE(out.str().find("RETURN"), std::string::npos);
    EXPECT_NE(out.str().find("!! 1 trailing byte(s)"), std::string::npos);
}

TEST(DisasmCommand, MissingFileNamesTheFile) {
    std::ostringstream out;
    cf::Status s = cf::app::runDisasm({"/no/such/stream.bin", true}, out);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().message(), "/no/such/stream.bin: cannot read file: No such file or directory");
}
