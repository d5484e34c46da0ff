#include "app/replay_command.h"

#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "cmdbuf/writer.h"

namespace a = cmdbuf::args;
namespace gcm = cmdbuf::gcm;

namespace {

std::string writeWords(const std::string& name, const std::vector<uint32_t>& words) {
    const auto dir = std::filesystem::temp_directory_path() / "cellframe_replay_test";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / name).string();
    std::ofstream out(path, std::ios::binary);
    for (uint32_t w : words) {
        const char le[4] = {static_cast<char>(w), static_cast<char>(w >> 8), static_cast<char>(w >> 16), static_cast<char>(w >> 24)};
        out.write(le, 4);
    }
    return path;
}

std::vector<uint32_t> stream(const std::function<void(cmdbuf::CommandWriter&)>& body) {
    std::vector<uint32_t> words(256);
    cmdbuf::CommandWriter w(words);
    body(w);
    EXPECT_FALSE(w.overflowed());
    words.resize(w.size());
    return words;
}

}  // namespace

TEST(Replay, ReportsLabelsReportsAndCounts) {
    const auto words = stream([](cmdbuf::CommandWriter& w) {
        (void)w.put(a::NV406E_SEMAPHORE_OFFSET{.offset = 64 * 16});
        (void)w.put(a::NV406E_SEMAPHORE_RELEASE{.value = 0xCAFE});
        (void)w.put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = 65 * 16});
        (void)w.put(a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = cf::gpu::backEndSemaphoreValue(7)});
        (void)w.put(a::NV4097_GET_REPORT{.offset = 0x30, .type = gcm::ReportType::ZPASS_PIXEL_CNT});
        (void)w.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = 0x30});
        (void)w.put(a::NV4097_CLEAR_SURFACE{.z = true});
        (void)w.call(w.offset() + 8);  // CALL over the RETURN below
        (void)w.jump(w.offset() + 8);
        (void)w.ret();
    });
    auto r = cf::app::replayRaw({writeWords("ok.bin", words), true, 500});
    ASSERT_TRUE(r.ok()) << r.error().message();
    const auto& j = r->json;
    EXPECT_TRUE(j["fault"].is_null()) << j.dump();
    EXPECT_EQ(j["labels"]["64"], 0xCAFE);
    EXPECT_EQ(j["labels"]["65"], 7);
    EXPECT_EQ(j["labels"].size(), 2u);
    ASSERT_EQ(j["reports"].size(), 1u);
    EXPECT_EQ(j["reports"][0]["offset"], 0x30);
    EXPECT_EQ(j["reports"][0]["value"], 0);
    EXPECT_EQ(j["words_read"], words.size());
    EXPECT_EQ(j["draws"], 0);
    EXPECT_EQ(j["clears_skipped"], 1);
    EXPECT_EQ(j["get"], words.size() * 4);
}

TEST(Replay, AFaultIsReportedWithItsDiagnostic) {
    const auto words = stream([](cmdbuf::CommandWriter& w) {
        (void)w.nop(2);
        (void)w.call(0x100000);  // beyond the mapped MiB
    });
    auto r = cf::app::replayRaw({writeWords("bad.bin", words), true, 500});
    ASSERT_TRUE(r.ok());
    ASSERT_TRUE(r->fault.has_value());
    EXPECT_EQ(r->json["fault"]["kind"], "bad_jump_target");
    EXPECT_EQ(r->json["fault"]["get"], 8);
    EXPECT_EQ(r->json["fault"]["word"], 0x100002);
    EXPECT_NE(formatReplayTable(*r).find("fault: bad_jump_target"), std::string::npos);
}

TEST(Replay, UnpatchedSlotHangsAfterTheWatchdog) {
    const auto words = stream([](cmdbuf::CommandWriter& w) { (void)w.jumpToSelf(); });
    auto r = cf::app::replayRaw({writeWords("spin.bin", words), true, 20});
    ASSERT_TRUE(r.ok());
    ASSERT_TRUE(r->fault.has_value());
    EXPECT_EQ(r->json["fault"]["kind"], "hang");
    EXPECT_GT(r->json["starvation_ns"].get<uint64_t>(), 19'000'000u);
}

TEST(Replay, BadInputIsAnError) {
    auto empty = cf::app::replayRaw({writeWords("empty.bin", {}), true, 500});
    ASSERT_FALSE(empty.ok());
    EXPECT_EQ(empty.error().code, cf::ExitCode::kBadInput);
    auto notRaw = cf::app::replayRaw({writeWords("x.bin", {0}), false, 500});
    ASSERT_FALSE(notRaw.ok());
    EXPECT_EQ(notRaw.error().code, cf::ExitCode::kUsage);
}
