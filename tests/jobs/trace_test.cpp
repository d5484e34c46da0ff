// Per-job trace events: name, SPU, start, duration and DMA bytes, on tracks named SPU0…SPUn.
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/trace.h"
#include "jobs/spu_pool.h"

namespace cf::jobs {
namespace {

TEST(JobTrace, EveryJobIsASpanOnItsSpuTrack) {
    TraceRecorder rec;
    rec.setEnabled(true);
    alignas(16) static std::byte input[1024];
    constexpr int kJobs = 30;
    alignas(16) static std::byte output[kJobs][512];  // each job writes its own
    {
        SpuPool pool({.spus = 3, .trace = &rec});
        DependencyCounter done;
        for (int i = 0; i < kJobs; ++i)
            pool.submit({.name = "cull", .entry = [] {}, .inputs = {{input, 1024}}, .outputs = {{output[i], 512}}},
                        {.signal = &done});
        pool.submit({.entry = [] {}, .mode = ExecMode::kDirect}, {.signal = &done});  // unnamed: "job"
        done.wait();
    }  // joined: every worker has named its track

    const nlohmann::json events = nlohmann::json::parse(rec.toJson())["traceEvents"];
    std::map<int, std::string> trackNames;
    for (const auto& e : events)
        if (e["ph"] == "M" && e["name"] == "thread_name") trackNames[e["tid"].get<int>()] = e["args"]["name"];
    for (int spu = 0; spu < 3; ++spu) {
        bool found = false;
        for (const auto& [tid, name] : trackNames) found |= name == "SPU" + std::to_string(spu);
        EXPECT_TRUE(found) << "no track named SPU" << spu;
    }

    int cull = 0, unnamed = 0;
    for (const auto& e : events) {
        if (e["ph"] != "X") continue;
        EXPECT_EQ(e["cat"], "spu");
        const int spu = e["args"]["spu"];
        ASSERT_GE(spu, 0);
        ASSERT_LT(spu, 3);
        EXPECT_EQ(trackNames[e["tid"].get<int>()], "SPU" + std::to_string(spu)) << "event on the wrong track";
        EXPECT_GE(e["dur"].get<double>(), 0.0);
        EXPECT_GE(e["ts"].get<double>(), 0.0);
        EXPECT_EQ(e["args"]["failed"], 0);
        if (e["name"] == "cull") {
            ++cull;
            EXPECT_EQ(e["args"]["dma_get_bytes"], 1024);
            EXPECT_EQ(e["args"]["dma_put_bytes"], 512);
        } else if (e["name"] == "job") {
            ++unnamed;
            EXPECT_EQ(e["args"]["dma_get_bytes"], 0);
        }
    }
    EXPECT_EQ(cull, kJobs);
    EXPECT_EQ(unnamed, 1);
}

TEST(JobTrace, FailedJobsAreMarked) {
    TraceRecorder rec;
    rec.setEnabled(true);
    SpuPool pool({.spus = 1, .trace = &rec});
    DependencyCounter done;
    pool.submit({.name = "bad", .entry = [] { throw 42; }}, {.signal = &done});
    EXPECT_THROW(done.wait(), int);
    pool.shutdown();
    int failed = 0;
    const nlohmann::json trace = nlohmann::json::parse(rec.toJson());
    for (const auto& e : trace["traceEvents"])
        if (e["ph"] == "X" && e["name"] == "bad") failed += e["args"]["failed"].get<int>();
    EXPECT_EQ(failed, 1);
}

TEST(JobTrace, DisabledRecorderGetsNoEvents) {
    TraceRecorder rec;
    SpuPool pool({.spus = 2, .trace = &rec});
    DependencyCounter done;
    for (int i = 0; i < 20; ++i) pool.submit({.name = "quiet", .entry = [] {}}, {.signal = &done});
    done.wait();
    EXPECT_EQ(rec.eventCount(), 0u);
}

}  // namespace
}  // namespace cf::jobs
