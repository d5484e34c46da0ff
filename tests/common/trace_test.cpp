#include "common/trace.h"

#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

nlohmann::json events(const cf::TraceRecorder& rec) { return nlohmann::json::parse(rec.toJson())["traceEvents"]; }

}  // namespace

TEST(Trace, DisabledRecorderRecordsNothing) {
    cf::TraceRecorder rec;
    rec.complete("job", "spu", 0, 10);
    rec.instant("fence", "rsx", 5);
    rec.counter("blocks", 5, 3);
    { cf::TraceScope s(&rec, "scope", "ppu"); }
    EXPECT_EQ(rec.eventCount(), 0u);
}

TEST(Trace, WritesChromeTraceEvents) {
    cf::TraceRecorder rec;
    rec.setEnabled(true);
    rec.nameProcess(7, "RSX (simulated clock)");
    rec.nameThread({7, 1}, "FIFO");
    rec.complete("GEOMETRY", "rsx", 2000, 1500, {{"draws", 12}}, {7, 1});
    rec.instant("fence 70", "rsx", 4000, {}, {7, 1});
    rec.counter("free blocks", 3000, 5.0, 7);

    const nlohmann::json ev = events(rec);
    int meta = 0, complete = 0, instant = 0, counter = 0;
    for (const auto& e : ev) {
        const std::string ph = e["ph"];
        if (ph == "M") ++meta;
        if (ph == "X") {
            ++complete;
            EXPECT_EQ(e["name"], "GEOMETRY");
            EXPECT_DOUBLE_EQ(e["ts"].get<double>(), 2.0);  // microseconds
            EXPECT_DOUBLE_EQ(e["dur"].get<double>(), 1.5);
            EXPECT_EQ(e["pid"], 7);
            EXPECT_EQ(e["args"]["draws"], 12);
        }
        if (ph == "i") ++instant;
        if (ph == "C") {
            ++counter;
            EXPECT_DOUBLE_EQ(e["args"]["value"].get<double>(), 5.0);
        }
    }
    EXPECT_EQ(meta, 2);
    EXPECT_EQ(complete, 1);
    EXPECT_EQ(instant, 1);
    EXPECT_EQ(counter, 1);
}

TEST(Trace, ScopeMeasuresOnCallingThread) {
    cf::TraceRecorder rec;
    rec.setEnabled(true);
    { cf::TraceScope s(&rec, "ppu frame", "ppu"); }
    const nlohmann::json ev = events(rec);
    ASSERT_EQ(ev.size(), 1u);
    EXPECT_EQ(ev[0]["tid"], cf::hostThreadId());
    EXPECT_GE(ev[0]["dur"].get<double>(), 0.0);
}

// Many threads record at once: nothing is lost and the output stays valid JSON (run under TSan).
TEST(Trace, ConcurrentRecordingLosesNothing) {
    cf::TraceRecorder rec;
    rec.setEnabled(true);
    constexpr int kThreads = 6, kPerThread = 2000;
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
        threads.emplace_back([&rec, t] {
            rec.nameCurrentThread("SPU" + std::to_string(t));
            for (int i = 0; i < kPerThread; ++i) rec.complete("job", "spu", rec.nowNs(), 1, {{"i", i}});
        });
    }
    for (auto& th : threads) th.join();
    EXPECT_EQ(rec.eventCount(), size_t{kThreads * kPerThread});
    const nlohmann::json ev = events(rec);
    EXPECT_EQ(ev.size(), size_t{kThreads * kPerThread + kThreads});  // + one thread_name each
}

TEST(Trace, WriteJsonReplacesFileWhole) {
    const auto dir = std::filesystem::temp_directory_path() / "cellframe_trace_test";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "t.json").string();
    cf::TraceRecorder rec;
    rec.setEnabled(true);
    rec.instant("a", "x", 1);
    ASSERT_TRUE(rec.writeJson(path).ok());
    std::ifstream in(path);
    const auto j = nlohmann::json::parse(in);
    EXPECT_EQ(j["traceEvents"].size(), 1u);
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST(Trace, WriteJsonToMissingDirectoryIsAnError) {
    cf::TraceRecorder rec;
    cf::Status s = rec.writeJson("/nonexistent-dir/x/trace.json");
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().message().find("/nonexistent-dir/x/trace.json"), std::string::npos);
}
