// Labels, semaphores, SET_REFERENCE, reports and conditional rendering, with their real
// ordering semantics. Draws are held "in flight" in the back end with a Gate in the
// sampleCounter hook, so front-end versus back-end ordering is observable.
#include <atomic>
#include <cstring>
#include <thread>

#include "harness.h"

using namespace cf::gpu;
using namespace cf::gpu::test;

namespace {

RsxConfig gated(Gate& gate, uint64_t samples = 0) {
    RsxConfig c = smallConfig();
    c.sampleCounter = [&gate, samples](const DrawInfo&) {
        gate.wait();
        return samples;
    };
    return c;
}

}  // namespace

TEST(Semaphores, AcquireBlocksUntilAnotherThreadReleasesTheLabel) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV406E_SEMAPHORE_OFFSET{.offset = 70 * 16}));
    ASSERT_TRUE(f.w.put(a::NV406E_SEMAPHORE_ACQUIRE{.value = 1}));
    ASSERT_TRUE(emitCommandLabel(f.w, 71, 5));
    f.kick();
    ASSERT_TRUE(eventually([&] { return f.rsx.get() == 12; }));  // parked on the acquire
    EXPECT_EQ(f.rsx.memory().readLabel(71), 0u);
    f.rsx.memory().writeLabel(70, 2);  // not equal: still blocked
    EXPECT_EQ(f.rsx.waitIdle(std::chrono::milliseconds(20)), WaitResult::kTimeout);
    EXPECT_EQ(f.rsx.memory().readLabel(71), 0u);
    std::thread ppu([&] { f.rsx.memory().writeLabel(70, 1); });
    ppu.join();
    ASSERT_EQ(f.finish(), WaitResult::kIdle);
    EXPECT_EQ(f.rsx.memory().readLabel(71), 5u);
    EXPECT_GT(f.rsx.counters().acquireStallNs, 0u);
}

TEST(Semaphores, CommandLabelIsWrittenBeforeEarlierRenderingCompletes_BackEndLabelAfter) {
    Gate gate;
    Fifo f(gated(gate));
    ASSERT_TRUE(emitVertexArray(f.w));
    ASSERT_TRUE(emitDraw(f.w));
    ASSERT_TRUE(emitCommandLabel(f.w, 80, 1));   // front end: when the FIFO reaches it
    ASSERT_TRUE(emitBackEndLabel(f.w, 81, 1));   // back end: after the draw completes
    f.kick();
    ASSERT_TRUE(eventually([&] { return gate.entered.load() == 1; }));  // the draw is in flight
    ASSERT_TRUE(eventually([&] { return f.rsx.memory().readLabel(80) == 1; }));
    EXPECT_EQ(f.rsx.memory().readLabel(81), 0u) << "back-end label written before the draw completed";
    gate.open = true;
    ASSERT_EQ(f.finish(), WaitResult::kIdle);
    EXPECT_EQ(f.rsx.memory().readLabel(81), 1u);
}

TEST(Semaphores, BackEndReleaseSwapsBytes0And2) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = 90 * 16}));
    ASSERT_TRUE(f.w.put(a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = 0x11223344}));
    ASSERT_TRUE(emitBackEndLabel(f.w, 91, 0x11223344));  // pre-swapped as libgcm does
    ASSERT_TRUE(f.w.put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = 92 * 16}));
    ASSERT_TRUE(f.w.put(a::NV4097_TEXTURE_READ_SEMAPHORE_RELEASE{.value = 0x11223344}));
    f.run();
    EXPECT_EQ(f.rsx.memory().readLabel(90), 0x11443322u);
    EXPECT_EQ(f.rsx.memory().readLabel(91), 0x11223344u);
    EXPECT_EQ(f.rsx.memory().readLabel(92), 0x11223344u);  // texture label: no swap
    EXPECT_EQ(backEndSemaphoreValue(backEndSemaphoreValue(0xA1B2C3D4u)), 0xA1B2C3D4u);
    const RsxCounters k = f.rsx.counters();
    EXPECT_EQ(k.backEndLabelWrites, 2u);
    EXPECT_EQ(k.textureLabelWrites, 1u);
}

TEST(Semaphores, TextureLabelAlsoWaitsForEarlierDraws) {
    Gate gate;
    Fifo f(gated(gate));
    ASSERT_TRUE(emitVertexArray(f.w));
    ASSERT_TRUE(emitDraw(f.w));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = 100 * 16}));
    ASSERT_TRUE(f.w.put(a::NV4097_TEXTURE_READ_SEMAPHORE_RELEASE{.value = 7}));
    ASSERT_TRUE(emitCommandLabel(f.w, 101, 1));
    f.kick();
    ASSERT_TRUE(eventually([&] { return f.rsx.memory().readLabel(101) == 1; }));
    EXPECT_EQ(f.rsx.memory().readLabel(100), 0u);
    gate.open = true;
    ASSERT_EQ(f.finish(), WaitResult::kIdle);
    EXPECT_EQ(f.rsx.memory().readLabel(100), 7u);
}

TEST(Reference, WaitsForIdleThenSetsRef) {
    Gate gate;
    Fifo f(gated(gate));
    ASSERT_TRUE(emitVertexArray(f.w));
    ASSERT_TRUE(emitDraw(f.w));
    ASSERT_TRUE(emitCommandLabel(f.w, 110, 1));
    ASSERT_TRUE(f.w.put(a::NV406E_SET_REFERENCE{.value = 0x77}));
    f.kick();
    ASSERT_TRUE(eventually([&] { return f.rsx.memory().readLabel(110) == 1; }));  // front end passed the draw
    EXPECT_EQ(f.rsx.waitIdle(std::chrono::milliseconds(20)), WaitResult::kTimeout);
    EXPECT_EQ(f.rsx.ref(), 0u) << "REF set while rendering was still in flight";
    gate.open = true;
    ASSERT_EQ(f.finish(), WaitResult::kIdle);
    EXPECT_EQ(f.rsx.ref(), 0x77u);
    EXPECT_GT(f.rsx.counters().drainNs, 0u);
}

TEST(Reports, ZpassCountIsCumulativeSinceClear) {
    RsxConfig c = smallConfig();
    std::atomic<uint64_t> next{0};
    c.sampleCounter = [&next](const DrawInfo&) { return next.load(); };
    Fifo f(c);
    ASSERT_TRUE(emitVertexArray(f.w));
    ASSERT_TRUE(f.w.put(a::NV4097_CLEAR_REPORT_VALUE{.type = gcm::ReportType::ZPASS_PIXEL_CNT}));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = true}));
    next = 10;
    f.run();
    ASSERT_TRUE(emitDraw(f.w));
    f.run();
    next = 5;
    ASSERT_TRUE(emitDraw(f.w));
    ASSERT_TRUE(f.w.put(a::NV4097_GET_REPORT{.offset = 0x10, .type = gcm::ReportType::ZPASS_PIXEL_CNT}));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = false}));
    f.run();
    next = 1000;
    ASSERT_TRUE(emitDraw(f.w));  // counting disabled
    ASSERT_TRUE(f.w.put(a::NV4097_GET_REPORT{.offset = 0x20, .type = gcm::ReportType::ZPASS_PIXEL_CNT}));
    ASSERT_TRUE(f.w.put(a::NV4097_CLEAR_REPORT_VALUE{.type = gcm::ReportType::ZPASS_PIXEL_CNT}));
    ASSERT_TRUE(f.w.put(a::NV4097_GET_REPORT{.offset = 0x30, .type = gcm::ReportType::ZPASS_PIXEL_CNT}));
    f.run();
    const ReportEntry r1 = f.rsx.memory().readReport(0x10), r2 = f.rsx.memory().readReport(0x20),
                      r3 = f.rsx.memory().readReport(0x30);
    EXPECT_EQ(r1.value, 15u);
    EXPECT_EQ(r2.value, 15u);
    EXPECT_EQ(r3.value, 0u);
    EXPECT_GT(r1.timestamp, 0u);
    EXPECT_GT(r2.timestamp, r1.timestamp);  // GPU clock moved on (the draw in between)
    EXPECT_EQ(f.rsx.counters().reportsWritten, 3u);
    EXPECT_EQ(f.rsx.counters().samplesPassed, 1015u);
}

TEST(Reports, MainMemoryReportLocation) {
    // REPORT_LOCATION_MAIN: IO offset 0x0E000000 + offset.
    Fifo f;
    std::unique_ptr<uint32_t, decltype(&std::free)> page(static_cast<uint32_t*>(std::aligned_alloc(4096, kIoPageSize)), &std::free);
    std::fill_n(page.get(), kIoPageSize / 4, 0u);
    ASSERT_TRUE(f.rsx.memory().mapMainMemory(kMainReportIoBase, page.get(), kIoPageSize).ok());
    ASSERT_TRUE(f.w.put(a::NV4097_SET_CONTEXT_DMA_REPORT{.handle = gcm::ContextDma::REPORT_LOCATION_MAIN}));
    ASSERT_TRUE(f.w.put(a::NV4097_GET_REPORT{.offset = 0x100, .type = gcm::ReportType::ZPASS_PIXEL_CNT}));
    ASSERT_TRUE(f.w.put(a::NV4097_GET_REPORT{.offset = 0x2000000 - 16, .type = gcm::ReportType::ZPASS_PIXEL_CNT}));
    f.kick();
    ASSERT_EQ(f.finish(), WaitResult::kFaulted);  // the second is outside the mapped page
    EXPECT_EQ(f.rsx.fault()->kind, FaultKind::kBadAddress);
    uint64_t ts;
    std::memcpy(&ts, page.get() + 0x100 / 4, 8);
    EXPECT_GT(ts, 0u);
}

TEST(ConditionalRendering, SkipsDrawsAndClearsWhileTheReportIsZero) {
    Fifo f;
    ASSERT_TRUE(emitVertexArray(f.w));
    f.rsx.memory().writeReport(0x40, {1, 0, 0});
    f.rsx.memory().writeReport(0x50, {1, 9, 0});
    ASSERT_TRUE(f.w.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = 0x40}));
    ASSERT_TRUE(emitDraw(f.w));
    ASSERT_TRUE(f.w.put(a::NV4097_CLEAR_SURFACE{.z = true, .s = true}));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = 0x50}));
    ASSERT_TRUE(emitDraw(f.w, 6, gcm::Primitive::TRIANGLE_STRIP));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::always, .report = 0x40}));
    ASSERT_TRUE(emitDraw(f.w));
    ASSERT_TRUE(f.w.put(a::NV4097_CLEAR_SURFACE{.r = true}));
    f.run();
    const RsxCounters k = f.rsx.counters();
    EXPECT_EQ(k.drawsSkipped, 1u);
    EXPECT_EQ(k.clearsSkipped, 1u);
    EXPECT_EQ(k.draws, 2u);
    EXPECT_EQ(k.clears, 1u);
    EXPECT_EQ(k.drawsByPrimitive[gcm::Primitive::TRIANGLES], 1u);
    EXPECT_EQ(k.drawsByPrimitive[gcm::Primitive::TRIANGLE_STRIP], 1u);
}

namespace {
// The light pattern: an occlusion query on one draw, then a draw conditional on its report.
void queryThenConditionalDraw(Fifo& f) {
    ASSERT_TRUE(emitVertexArray(f.w));
    ASSERT_TRUE(f.w.put(a::NV4097_CLEAR_REPORT_VALUE{.type = gcm::ReportType::ZPASS_PIXEL_CNT}));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = true}));
    ASSERT_TRUE(emitDraw(f.w, 36));  // the query draw
    ASSERT_TRUE(f.w.put(a::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = false}));
    ASSERT_TRUE(f.w.put(a::NV4097_GET_REPORT{.offset = 0x60, .type = gcm::ReportType::ZPASS_PIXEL_CNT}));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_RENDER_ENABLE{.mode = gcm::RenderEnableMode::conditional, .report = 0x60}));
    ASSERT_TRUE(emitDraw(f.w, 36));  // the light, drawn only if the query saw samples
}
}  // namespace

TEST(ConditionalRendering, InOrderEvaluationSeesTheQueryOfTheSameStream) {
    for (uint64_t samples : {0u, 12u}) {
        RsxConfig c = smallConfig();
        c.sampleCounter = [samples](const DrawInfo& d) { return d.sequence == 0 ? samples : 100; };
        Fifo f(c);
        queryThenConditionalDraw(f);
        f.run();
        EXPECT_EQ(f.rsx.memory().readReport(0x60).value, samples);
        EXPECT_EQ(f.rsx.counters().draws, samples ? 2u : 1u) << samples;
        EXPECT_EQ(f.rsx.counters().drawsSkipped, samples ? 0u : 1u) << samples;
    }
}

// With front-end evaluation the condition reads report memory as it is when the front end
// reaches the draw — before the back end has finished the query draw and written the report.
// This is the hardware's race (drivers wait for the query; RPCS3 defers the evaluation).
TEST(ConditionalRendering, FrontEndEvaluationReadsAStaleQuery) {
    Gate gate;
    RsxConfig c = gated(gate, 12);
    c.conditional = ConditionalEvaluation::kFrontEnd;
    Fifo f(c);
    queryThenConditionalDraw(f);
    ASSERT_TRUE(emitCommandLabel(f.w, 120, 1));
    f.kick();
    ASSERT_TRUE(eventually([&] { return f.rsx.memory().readLabel(120) == 1; }));  // front end is past the light
    gate.open = true;
    ASSERT_EQ(f.finish(), WaitResult::kIdle);
    EXPECT_EQ(f.rsx.memory().readReport(0x60).value, 12u);  // the query did see samples …
    EXPECT_EQ(f.rsx.counters().drawsSkipped, 1u);           // … but the light was skipped on the stale 0
}

TEST(BackEnd, InlineBackEndGivesTheSameResults) {
    for (bool thread : {true, false}) {
        RsxConfig c = smallConfig();
        c.backEndThread = thread;
        c.sampleCounter = [](const DrawInfo& d) { return d.sequence == 0 ? 7 : 1; };
        Fifo f(c);
        queryThenConditionalDraw(f);
        ASSERT_TRUE(emitBackEndLabel(f.w, 130, 3));
        ASSERT_TRUE(f.w.put(a::NV406E_SET_REFERENCE{.value = 9}));
        f.run();
        EXPECT_EQ(f.rsx.memory().readReport(0x60).value, 7u);
        EXPECT_EQ(f.rsx.memory().readLabel(130), 3u);
        EXPECT_EQ(f.rsx.ref(), 9u);
        EXPECT_EQ(f.rsx.counters().draws, 2u);
    }
}

TEST(Draws, IndexedDrawsValidateTheIndexRange) {
    Fifo f;
    ASSERT_TRUE(emitVertexArray(f.w));
    const uint16_t indices[6] = {0, 1, 2, 2, 1, 40000};
    ASSERT_TRUE(f.rsx.memory().writeLocal(0x10000, std::as_bytes(std::span(indices))));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_INDEX_ARRAY_ADDRESS{.offset = 0x10000}));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_INDEX_ARRAY_DMA{.location = gcm::Location::LOCAL, .type = gcm::IndexType::U16}));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::TRIANGLES}));
    ASSERT_TRUE(f.w.put(a::NV4097_DRAW_INDEX_ARRAY{.first = 0, .count = 6}));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END}));
    f.run();  // vertex 40000 * 12 bytes is inside 16 MiB
    EXPECT_EQ(f.rsx.counters().draws, 1u);
    EXPECT_EQ(f.rsx.counters().vertices, 6u);
}
