// The per-pass figures from the counter list (gpu_emu/counters.inc): the PassObserver sums every
// observed counter of PassStats, and the stats JSON writes every one of them under its key.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string_view>

#include "frame_stats.h"
#include "gpu_emu/counters.h"
#include "renderer/frame.h"

using namespace cf;
using namespace cf::render;

namespace {

uint64_t value(std::string_view key, uint64_t seed) {
    for (size_t i = 0; i < std::size(gpu::kCounters); ++i)
        if (gpu::kCounters[i].key == key) return seed * 1000003 + i * 7919 + 1;
    ADD_FAILURE() << "no row with key " << key;
    return 0;
}

gpu::DrawCounters filledDraw(uint64_t seed) {
    gpu::DrawCounters d;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Observed(d.name = value(key, seed);)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
    return d;
}

}  // namespace

TEST(PassCounters, TheObserverSumsEveryObservedCounter) {
    PassObserver o;
    o.begin({"geometry", "lights"});
    const gpu::DrawCounters a = filledDraw(1), b = filledDraw(2);
    o.onDraw(a);
    o.onDraw(b);
    const std::vector<PassStats> passes = o.passes();
    ASSERT_FALSE(passes.empty());
    const PassStats& p = passes[0];
    EXPECT_EQ(p.draws, 2u);
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) \
    CF_COUNTER_IF_##Observed(CF_COUNTER_IF_##Pass(EXPECT_EQ(p.name, a.name + b.name) << #name;))
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
    for (size_t i = 1; i < passes.size(); ++i) EXPECT_EQ(passes[i].draws, 0u) << passes[i].name;  // no pass end yet
}

TEST(PassCounters, TheStatsJsonHasEveryPassCounterUnderItsKey) {
    FrameStats s;
    PassStats p;
    p.name = "geometry";
    p.hostMs = 1.5;
    p.estRsxMs = 0.25;
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) CF_COUNTER_IF_##Pass(p.name = value(key, 3);)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
    s.passes.push_back(p);
    const nlohmann::json j = nlohmann::json::parse(frameStatsJson(s, Scene{}, RenderOptions{}));
    ASSERT_EQ(j["passes"].size(), 1u);
    const nlohmann::json& e = j["passes"][0];
    size_t counters = 0;
    for (const gpu::CounterInfo& c : gpu::kCounters) {
        if (!c.pass) continue;
        ++counters;
        ASSERT_TRUE(e.contains(c.key)) << c.key;
        EXPECT_EQ(e[c.key].get<uint64_t>(), value(c.key, 3)) << c.key;
    }
    EXPECT_EQ(e["name"], "geometry");
    EXPECT_EQ(e["host_ms"], 1.5);
    EXPECT_EQ(e["est_rsx_ms"], 0.25);
    EXPECT_EQ(e.size(), counters + 3) << e.dump();  // name, host_ms, est_rsx_ms and the counters, nothing else
}

TEST(StatsJson, TheTransparentPassHasItsObjectsAndUberLights) {
    FrameStats s;
    s.transparent.objects = 7;
    s.transparent.uberLights = 19;
    RenderOptions o;
    o.transparent = false;
    const nlohmann::json j = nlohmann::json::parse(frameStatsJson(s, Scene{}, o));
    ASSERT_TRUE(j.contains("transparent")) << j.dump();
    EXPECT_EQ(j["transparent"]["objects"].get<uint64_t>(), 7u);
    EXPECT_EQ(j["transparent"]["uber_lights"].get<uint64_t>(), 19u);
    EXPECT_EQ(j["transparent"]["enabled"].get<bool>(), false);
}
