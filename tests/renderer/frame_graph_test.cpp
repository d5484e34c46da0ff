// The frame graph (renderer/src/frame_graph.h): placement never overlaps surfaces that are live at
// once, culled passes write nothing, and a read of a surface nobody wrote is an error at compile().
#include <gtest/gtest.h>

#include <mutex>
#include <random>
#include <vector>

#include "display/labels.h"
#include "display/runner.h"
#include "frame_graph.h"

namespace cf::render {
namespace {

SurfaceDesc rt(const std::string& name, uint32_t w, uint32_t h, bool persistent = false) {
    return {name, w, h, 1, SurfaceFormat::kA8R8G8B8, persistent};
}

bool overlaps(const FrameGraph& g, SurfaceId a, SurfaceId b) {
    return g.offset(a) < g.offset(b) + g.bytes(b) && g.offset(b) < g.offset(a) + g.bytes(a);
}

TEST(FrameGraph, TransientsAliasOnlyWhenTheirLifetimesDoNotOverlap) {
    // A chain a → b → c → d: a and c (and b and d) are never live together, so they may share.
    FrameGraph g;
    SurfaceId a = 0, b = 0, c = 0, d = 0;
    g.addPass("A", [&](PassBuilder& p) { a = p.create(rt("a", 64, 64)); }, nullptr);
    g.addPass("B", [&](PassBuilder& p) { p.read(a); b = p.create(rt("b", 64, 64)); }, nullptr);
    g.addPass("C", [&](PassBuilder& p) { p.read(b); c = p.create(rt("c", 64, 64)); }, nullptr);
    g.addPass("D", [&](PassBuilder& p) { p.read(c); d = p.create(rt("d", 64, 64)); p.sideEffect(); }, nullptr);
    ASSERT_TRUE(g.compile());
    EXPECT_FALSE(overlaps(g, a, b));
    EXPECT_FALSE(overlaps(g, b, c));
    EXPECT_FALSE(overlaps(g, c, d));
    EXPECT_EQ(g.offset(a), g.offset(c));  // first fit reuses a's memory
    EXPECT_EQ(g.offset(b), g.offset(d));
    EXPECT_EQ(g.end(), 2u * 64 * 64 * 4);
}

TEST(FrameGraph, RandomGraphsNeverOverlapLiveSurfaces) {
    std::mt19937 rng(7);
    for (int round = 0; round < 200; ++round) {
        FrameGraph g;
        std::vector<SurfaceId> made;
        std::vector<std::vector<SurfaceId>> uses;  // per pass, the surfaces it reads or writes
        const int passes = 2 + static_cast<int>(rng() % 10);
        for (int i = 0; i < passes; ++i)
            g.addPass("p" + std::to_string(i), [&](PassBuilder& p) {
                uses.emplace_back();
                for (SurfaceId s : made)
                    if (rng() % 3 == 0) p.read(s), uses.back().push_back(s);
                const uint32_t creates = rng() % 3;
                for (uint32_t k = 0; k < creates; ++k) {
                    made.push_back(p.create(rt("s", 8 + rng() % 200, 8 + rng() % 100, rng() % 5 == 0)));
                    uses.back().push_back(made.back());
                }
                if (rng() % 4 == 0) p.sideEffect();
            }, nullptr);
        ASSERT_TRUE(g.compile(4096, 256));
        // Two surfaces are live at once when some live pass lies within both their spans of live
        // uses (computed here from the declarations, not taken from the graph).
        std::vector<int> first(made.size(), -1), last(made.size(), -1);
        for (int i = 0; i < passes; ++i)
            if (!g.culled(static_cast<uint32_t>(i)))
                for (SurfaceId s : uses[static_cast<size_t>(i)]) {
                    if (first[s] < 0) first[s] = i;
                    last[s] = i;
                }
        auto liveTogether = [&](SurfaceId a, SurfaceId b) {
            return first[a] >= 0 && first[b] >= 0 && first[a] <= last[b] && first[b] <= last[a];
        };
        for (SurfaceId x = 0; x < g.surfaceCount(); ++x) {
            if (!g.placed(x)) continue;  // only culled passes use it
            EXPECT_GE(g.offset(x), 4096u);
            EXPECT_LE(g.offset(x) + g.bytes(x), g.end());
            for (SurfaceId y = x + 1; y < g.surfaceCount(); ++y) {
                if (!g.placed(y)) continue;
                const bool persistent = g.surface(x).persistent || g.surface(y).persistent;
                if (persistent || liveTogether(x, y)) {
                    EXPECT_FALSE(overlaps(g, x, y)) << "round " << round << ": surfaces " << x << " and " << y;
                }
            }
        }
    }
}

TEST(FrameGraph, PersistentSurfacesKeepTheirOffsetsAcrossFrames) {
    auto build = [](bool extraTransient) {
        FrameGraph g;
        SurfaceId history = 0;
        g.addPass("scratch", [&](PassBuilder& p) {
            if (extraTransient) p.create(rt("scratch", 300, 200));
        }, nullptr);
        g.addPass("motion", [&](PassBuilder& p) {
            history = p.create(rt("history", 128, 128, true));
            p.read(history);  // last frame's: a persistent surface may be read before it is written
        }, nullptr);
        EXPECT_TRUE(g.compile());
        EXPECT_FALSE(g.culled(1));  // writes a persistent surface: the next frame reads it
        return g.offset(history);
    };
    EXPECT_EQ(build(false), build(true));
}

// Counts the pass-end labels the RSX's back end writes.
class LabelLog final : public gpu::RsxObserver {
public:
    void onLabelWrite(uint32_t index, uint32_t value, gpu::LabelWriter writer) override {
        if (index != display::labels::kPassEnd || writer != gpu::LabelWriter::kBackEnd) return;
        std::lock_guard lk(m_mutex);
        m_values.push_back(value);
    }
    std::vector<uint32_t> values() const {
        std::lock_guard lk(m_mutex);
        return m_values;
    }

private:
    mutable std::mutex m_mutex;
    std::vector<uint32_t> m_values;
};

TEST(FrameGraph, ACulledPassIsNotRecordedAndWritesNoCommands) {
    FrameGraph g;
    SurfaceId gbuffer = 0;
    int unusedRecorded = 0;
    auto job = [](const std::string& name) {
        return std::vector<display::ListJob>{{name, [](alloc::SubListWriter&, int) -> Status { return {}; }}};
    };
    g.addPass("geometry", [&](PassBuilder& p) { gbuffer = p.create(rt("gbuffer", 32, 32)); },
              [&](const FrameGraph&) { return job("geometry"); });
    g.addPass("unused", [&](PassBuilder& p) { p.read(gbuffer); p.create(rt("nobody reads this", 32, 32)); },
              [&](const FrameGraph&) { ++unusedRecorded; return job("unused"); });
    g.addPass("tonemap", [&](PassBuilder& p) { p.read(gbuffer); p.create(rt("ldr", 32, 32)); p.sideEffect(); },
              nullptr);  // records no job: the graph gives it one that writes its label
    ASSERT_TRUE(g.compile());
    EXPECT_FALSE(g.culled(0));
    EXPECT_TRUE(g.culled(1));
    EXPECT_FALSE(g.culled(2));
    const std::vector<display::ListJob> jobs = g.jobs();
    EXPECT_EQ(unusedRecorded, 0);
    ASSERT_EQ(jobs.size(), 2u);
    EXPECT_EQ(jobs[0].name, "geometry");
    EXPECT_EQ(jobs[1].name, "tonemap");

    // On the RSX: the live passes' labels, in order, and nothing from the culled one.
    LabelLog log;
    display::RunnerConfig rc;
    rc.spus = 2;
    rc.localMemoryBytes = size_t{16} << 20;
    rc.observer = &log;
    display::DisplayRunner runner(rc);
    auto r = runner.runFrame(jobs);
    ASSERT_TRUE(r) << r.error().message();
    EXPECT_EQ(log.values(), (std::vector<uint32_t>{0, 2}));
}

TEST(FrameGraph, AnExportedSurfaceKeepsItsWriterAndIsNeverAliased) {
    // The G-buffer is read back by the host after the frame: its pass lives although no pass reads
    // it, and the post target created after its last pass must not take its memory. The shadow
    // map, used by one pass only, may.
    FrameGraph g;
    SurfaceId gbuffer = 0, shadow = 0, resolved = 0, ldr = 0;
    g.addPass("geometry", [&](PassBuilder& p) { gbuffer = p.create(rt("gbuffer", 64, 64)); }, nullptr);
    g.addPass("lights", [&](PassBuilder& p) {
        p.read(gbuffer);
        shadow = p.create(rt("shadow map", 64, 64));
        p.write(gbuffer);
    }, nullptr);
    g.addPass("resolve", [&](PassBuilder& p) { p.read(gbuffer); resolved = p.create(rt("resolved", 64, 64)); }, nullptr);
    g.addPass("tonemap", [&](PassBuilder& p) { p.read(resolved); ldr = p.create(rt("ldr", 64, 64)); }, nullptr);
    g.exportSurface(gbuffer);
    g.exportSurface(ldr);
    ASSERT_TRUE(g.compile());
    for (uint32_t i = 0; i < g.passCount(); ++i) EXPECT_FALSE(g.culled(i)) << g.passName(i);
    EXPECT_EQ(g.lifetime(gbuffer).second, g.passCount());
    EXPECT_FALSE(overlaps(g, gbuffer, resolved));
    EXPECT_FALSE(overlaps(g, gbuffer, ldr));
    EXPECT_FALSE(overlaps(g, resolved, ldr));
    EXPECT_EQ(g.offset(resolved), g.offset(shadow));  // the shadow map is dead after the lights

    // Without the exports nothing is needed: every pass is culled.
    FrameGraph h;
    SurfaceId a = 0;
    h.addPass("geometry", [&](PassBuilder& p) { a = p.create(rt("gbuffer", 8, 8)); }, nullptr);
    h.addPass("tonemap", [&](PassBuilder& p) { p.read(a); p.create(rt("ldr", 8, 8)); }, nullptr);
    ASSERT_TRUE(h.compile());
    EXPECT_TRUE(h.culled(0));
    EXPECT_TRUE(h.culled(1));
}

TEST(FrameGraph, TheDotDumpNamesEveryPassAndSurface) {
    FrameGraph g;
    SurfaceId a = 0;
    g.addPass("geometry \"main\"", [&](PassBuilder& p) { a = p.create({"RT0", 320, 180, 2, SurfaceFormat::kA8R8G8B8}); }, nullptr);
    g.addPass("unused", [&](PassBuilder& p) { p.read(a); p.create(rt("scratch", 8, 8)); }, nullptr);
    g.exportSurface(a);
    ASSERT_TRUE(g.compile());
    const std::string dot = g.dot();
    EXPECT_EQ(dot.rfind("digraph frame {", 0), 0u) << dot;
    EXPECT_NE(dot.find("geometry \\\"main\\\""), std::string::npos) << dot;  // quotes escaped
    EXPECT_NE(dot.find("320x180 x2 samples A8R8G8B8"), std::string::npos) << dot;
    EXPECT_NE(dot.find("450.0 KiB at 0x00000000"), std::string::npos) << dot;
    EXPECT_NE(dot.find("(culled)"), std::string::npos) << dot;
    EXPECT_NE(dot.find("scratch\\n8x8 A8R8G8B8\\n256 B (not placed)"), std::string::npos) << dot;
    EXPECT_NE(dot.find("p0 -> s0"), std::string::npos) << dot;
    EXPECT_NE(dot.find("s0 -> p1"), std::string::npos) << dot;
}

TEST(FrameGraph, ReadingASurfaceNobodyWroteIsAnErrorAtCompile) {
    // The light accumulation exists for the whole frame, but the lights pass is placed before the
    // pass that clears it: command order is pass order, so it would read garbage.
    FrameGraph g;
    const SurfaceId accum = g.declare(rt("accum", 8, 8));
    g.addPass("lights", [&](PassBuilder& p) { p.read(accum); p.write(accum); p.sideEffect(); }, nullptr);
    g.addPass("setup", [&](PassBuilder& p) { p.write(accum); }, nullptr);
    const Status s = g.compile();
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().why.find("'lights'"), std::string::npos) << s.error().message();
    EXPECT_NE(s.error().why.find("'accum'"), std::string::npos) << s.error().message();

    // In the right order the same graph compiles.
    FrameGraph h;
    const SurfaceId accum2 = h.declare(rt("accum", 8, 8));
    h.addPass("setup", [&](PassBuilder& p) { p.write(accum2); }, nullptr);
    h.addPass("lights", [&](PassBuilder& p) { p.read(accum2); p.write(accum2); p.sideEffect(); }, nullptr);
    EXPECT_TRUE(h.compile());
}

}  // namespace
}  // namespace cf::render
