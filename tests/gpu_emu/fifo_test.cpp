// The FIFO: put/get, flow control, the register file, faults and the watchdog.
#include <atomic>
#include <mutex>
#include <thread>
#include <tuple>
#include <vector>

#include "harness.h"

using namespace cf::gpu;
using namespace cf::gpu::test;
using cmdbuf::Method;

TEST(Fifo, RegisterWritesReachTheRegisterFile) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.25f}));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_TEXTURE_OFFSET{.offset = 0x4000}, 5));
    const uint32_t c[4] = {std::bit_cast<uint32_t>(1.f), std::bit_cast<uint32_t>(2.f), std::bit_cast<uint32_t>(3.f),
                           std::bit_cast<uint32_t>(4.f)};
    ASSERT_TRUE(f.w.put(a::NV4097_SET_TRANSFORM_CONSTANT_LOAD{.slot = 467}));
    ASSERT_TRUE(f.w.putArray(Method::NV4097_SET_TRANSFORM_CONSTANT, 0, c));
    f.run();
    EXPECT_EQ(f.rsx.get(), f.w.offset());
    EXPECT_EQ(f.rsx.registerValue(0x0384), 0x3E800000u);
    EXPECT_EQ(f.rsx.registerValue(0x1A00 + 5 * 0x20), 0x4000u);
    EXPECT_EQ(f.rsx.transformConstant(467, 3), 4.f);
    const RsxCounters k = f.rsx.counters();
    EXPECT_EQ(k.wordsRead, f.w.size());
    EXPECT_EQ(k.methodWords, 7u);
    EXPECT_GT(k.gpuCycles, 0u);
}

TEST(Fifo, PutAdvancesInSteps) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LESS}));
    f.run();
    ASSERT_TRUE(f.w.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::GEQUAL}));
    f.run();
    EXPECT_EQ(f.rsx.registerValue(0x0A6C), gcm::CompareFunc::GEQUAL);
    EXPECT_EQ(f.rsx.counters().wordsRead, 4u);
}

TEST(Fifo, PutInsideAPacketWaitsForTheRest) {
    Fifo f;
    const uint32_t c[4] = {1, 2, 3, 4};
    ASSERT_TRUE(f.w.put(a::NV4097_SET_TRANSFORM_CONSTANT_LOAD{.slot = 0}));
    ASSERT_TRUE(f.w.putArray(Method::NV4097_SET_TRANSFORM_CONSTANT, 0, c));
    f.rsx.setPut(f.w.offset() - 8);  // header and two of four data words
    EXPECT_EQ(f.rsx.waitIdle(std::chrono::milliseconds(50)), WaitResult::kTimeout);
    EXPECT_EQ(f.rsx.get(), 8u);      // parked on the packet's header
    f.run();
    EXPECT_EQ(f.rsx.transformConstant(0, 3), std::bit_cast<float>(4u));
}

TEST(Fifo, NopsJumpsCallsAndReturns) {
    Fifo f;
    ASSERT_TRUE(f.w.nop(3));
    ASSERT_TRUE(f.w.jump(0x100));                 // old jump over garbage
    f.word(f.w.offset()) = 0xFFFFFFFF;            // never executed
    auto at100 = f.sub(0x100);
    ASSERT_TRUE(at100.call(0x200));
    ASSERT_TRUE(at100.jumpNew(0x300));
    auto at200 = f.sub(0x200);
    ASSERT_TRUE(at200.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = 9}));
    ASSERT_TRUE(at200.ret());
    auto at300 = f.sub(0x300);
    ASSERT_TRUE(at300.put(a::NV4097_SET_STENCIL_MASK{.mask = 0x7F}));
    f.rsx.setPut(at300.offset());
    ASSERT_EQ(f.finish(), WaitResult::kIdle) << f.rsx.fault()->message;
    EXPECT_EQ(f.rsx.registerValue(0x0334), 9u);
    EXPECT_EQ(f.rsx.registerValue(0x032C), 0x7Fu);
    const RsxCounters k = f.rsx.counters();
    EXPECT_EQ(k.nops, 3u);
    EXPECT_EQ(k.jumps, 2u);
    EXPECT_EQ(k.calls, 1u);
    EXPECT_EQ(k.returns, 1u);
}

namespace {
void expectFault(Fifo& f, FaultKind kind, uint32_t get, const std::string& text) {
    f.kick();
    ASSERT_EQ(f.finish(), WaitResult::kFaulted);
    const auto fault = f.rsx.fault();
    ASSERT_TRUE(fault.has_value());
    EXPECT_EQ(fault->kind, kind) << faultKindName(fault->kind) << ": " << fault->message;
    EXPECT_EQ(fault->get, get) << fault->message;
    EXPECT_EQ(f.rsx.get(), get);
    EXPECT_NE(fault->message.find(text), std::string::npos) << fault->message;
}
}  // namespace

TEST(Faults, NestedCall) {
    Fifo f;
    ASSERT_TRUE(f.w.call(0x100));
    auto s = f.sub(0x100);
    ASSERT_TRUE(s.call(0x200));
    expectFault(f, FaultKind::kNestedCall, 0x100, "one level only");
    EXPECT_EQ(f.rsx.fault()->word, 0x202u);
}

TEST(Faults, ReturnWithoutCall) {
    Fifo f;
    ASSERT_TRUE(f.w.nop());
    ASSERT_TRUE(f.w.ret());
    expectFault(f, FaultKind::kReturnWithoutCall, 4, "RETURN");
}

TEST(Faults, JumpOutOfMappedMemory) {
    Fifo f;
    ASSERT_TRUE(f.w.jump(0x0800000));  // 8 MiB: not mapped
    expectFault(f, FaultKind::kBadJumpTarget, 0, "0x800000");
    Fifo g;
    ASSERT_TRUE(g.w.call(0x1000000));
    expectFault(g, FaultKind::kBadJumpTarget, 0, "CALL");
}

TEST(Faults, UnknownMethodAndInvalidWord) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV4097_SET_DEPTH_MASK{.enable = true}));
    ASSERT_TRUE(f.w.putWord(cmdbuf::methodHeader(0x0390, 1)));
    ASSERT_TRUE(f.w.putWord(7));
    expectFault(f, FaultKind::kUnknownMethod, 12, "0x390");
    Fifo g;
    ASSERT_TRUE(g.w.putWord(0x00010000));
    expectFault(g, FaultKind::kInvalidCommand, 0, "neither");
}

TEST(Faults, MisalignedLabel) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = 0x404}));
    expectFault(f, FaultKind::kMisalignedLabel, 4, "16-byte aligned");
}

TEST(Faults, InvalidArguments) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV4097_DRAW_ARRAYS{.first = 0, .count = 3}));
    expectFault(f, FaultKind::kInvalidArgument, 4, "outside SET_BEGIN_END");
    Fifo g;
    ASSERT_TRUE(emitDraw(g.w));  // no vertex array enabled
    expectFault(g, FaultKind::kInvalidArgument, 20, "no vertex array");
    Fifo h;
    ASSERT_TRUE(h.w.put(a::NV4097_SET_RENDER_ENABLE{.mode = 3, .report = 0}));
    expectFault(h, FaultKind::kInvalidArgument, 4, "mode 3");
    Fifo i;
    ASSERT_TRUE(i.w.put(a::NV4097_SET_TRANSFORM_CONSTANT_LOAD{.slot = 468}));
    ASSERT_TRUE(i.w.putRaw(Method::NV4097_SET_TRANSFORM_CONSTANT, 0, 0));
    expectFault(i, FaultKind::kInvalidArgument, 12, "transform constant 468");
}

TEST(Faults, VertexArrayOutsideMemory) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = 12}, 0));
    ASSERT_TRUE(f.w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = (16u << 20) - 24, .location = gcm::Location::LOCAL}, 0));
    ASSERT_TRUE(emitDraw(f.w, 3));  // needs 36 bytes, 24 remain
    expectFault(f, FaultKind::kBadAddress, 36, "does not hold vertices 0..2");
}

TEST(Faults, PacketRunningOffItsRegion) {
    Fifo f;
    f.w = f.sub(Fifo::kBytes - 8, 2);
    ASSERT_TRUE(f.w.putWord(cmdbuf::methodHeader(0x1F00, 4)));
    ASSERT_TRUE(f.w.putWord(0));
    ASSERT_TRUE(f.rsx.waitIdle(std::chrono::milliseconds(1000)) == WaitResult::kIdle);
    f.rsx.setGetPut(Fifo::kBytes - 8, 0);  // put elsewhere: fetch runs to the region's end
    ASSERT_EQ(f.finish(), WaitResult::kFaulted);
    EXPECT_EQ(f.rsx.fault()->kind, FaultKind::kBadAddress) << f.rsx.fault()->message;
    EXPECT_NE(f.rsx.fault()->message.find("runs past the end"), std::string::npos);
}

TEST(Fifo, JumpToSelfSpinsUntilPatchedAndCountsStarvation) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV4097_SET_DEPTH_MASK{.enable = true}));
    const uint32_t slot = f.w.jumpToSelf();
    ASSERT_TRUE(f.w.put(a::NV4097_SET_STENCIL_MASK{.mask = 0x33}));
    auto sublist = f.sub(0x1000);
    ASSERT_TRUE(sublist.put(a::NV4097_SET_STENCIL_FUNC_REF{.ref = 4}));
    ASSERT_TRUE(sublist.ret());
    f.kick();
    // The RSX parks get on the slot and spins there.
    ASSERT_TRUE(eventually([&] { return f.rsx.get() == slot; }));
    EXPECT_EQ(f.rsx.waitIdle(std::chrono::milliseconds(20)), WaitResult::kTimeout);
    EXPECT_EQ(f.rsx.registerValue(0x0334), 0u);  // the sub-list has not run
    // An SPU finishing its job patches the slot into a CALL, with release ordering.
    std::thread spu([&] { std::atomic_ref<uint32_t>(f.word(slot)).store(cmdbuf::callWord(0x1000), std::memory_order_release); });
    spu.join();
    ASSERT_EQ(f.finish(), WaitResult::kIdle);
    EXPECT_EQ(f.rsx.registerValue(0x0334), 4u);
    EXPECT_EQ(f.rsx.registerValue(0x032C), 0x33u);
    EXPECT_GE(f.rsx.counters().starvationNs, 20'000'000u);
}

TEST(Watchdog, UnpatchedSlotIsAHang) {
    RsxConfig c = smallConfig();
    c.watchdog = std::chrono::milliseconds(30);
    Fifo f(c);
    ASSERT_TRUE(f.w.nop(2));
    const uint32_t slot = f.w.jumpToSelf();
    expectFault(f, FaultKind::kHang, slot, "never patched");
}

TEST(Watchdog, AcquireThatNeverHappensNamesLabelAndValue) {
    RsxConfig c = smallConfig();
    c.watchdog = std::chrono::milliseconds(30);
    Fifo f(c);
    ASSERT_TRUE(f.w.put(a::NV406E_SEMAPHORE_OFFSET{.offset = 70 * 16}));
    ASSERT_TRUE(f.w.put(a::NV406E_SEMAPHORE_ACQUIRE{.value = 3}));
    expectFault(f, FaultKind::kHang, 12, "label 70");
    EXPECT_NE(f.rsx.fault()->message.find("never equalled 0x3"), std::string::npos);
}

TEST(Watchdog, JumpLoopIsAHang) {
    Fifo f;
    ASSERT_TRUE(f.w.jump(0x40));
    auto s = f.sub(0x40);
    ASSERT_TRUE(s.jumpNew(0x0));
    f.rsx.setPut(0x80);
    ASSERT_EQ(f.finish(20000), WaitResult::kFaulted);
    EXPECT_EQ(f.rsx.fault()->kind, FaultKind::kHang);
    EXPECT_NE(f.rsx.fault()->message.find("loop"), std::string::npos);
}

TEST(Watchdog, HostCanStopALoopWithCommands) {
    Fifo f;
    ASSERT_TRUE(f.w.put(a::NV4097_SET_DEPTH_MASK{.enable = true}));
    ASSERT_TRUE(f.w.jump(0));
    f.rsx.setPut(0x100);
    EXPECT_EQ(f.finish(50), WaitResult::kTimeout);
    f.rsx.raiseHang("replay did not finish within 50 ms");
    EXPECT_EQ(f.finish(), WaitResult::kFaulted);
    EXPECT_EQ(f.rsx.fault()->kind, FaultKind::kHang);
    EXPECT_GT(f.rsx.counters().wordsRead, 3u);
}

TEST(Instances, AFaultInOneLeavesTheOtherRunning) {
    Fifo bad, good;
    ASSERT_TRUE(bad.w.ret());
    bad.kick();
    ASSERT_TRUE(good.w.put(a::NV4097_SET_DEPTH_MASK{.enable = true}));
    good.run();
    ASSERT_EQ(bad.finish(), WaitResult::kFaulted);
    ASSERT_TRUE(good.w.put(a::NV4097_SET_STENCIL_MASK{.mask = 1}));
    good.run();
    EXPECT_FALSE(good.rsx.fault().has_value());
    EXPECT_EQ(good.rsx.registerValue(0x032C), 1u);
}

TEST(Trace, WaitsLabelsAndFaultsAreRecorded) {
    cf::TraceRecorder trace;
    trace.setEnabled(true);
    RsxConfig c = smallConfig();
    c.trace = &trace;
    c.watchdog = std::chrono::milliseconds(20);
    Fifo f(c);
    ASSERT_TRUE(emitBackEndLabel(f.w, 64, 1));
    (void)f.w.jumpToSelf();
    f.kick();
    ASSERT_EQ(f.finish(), WaitResult::kFaulted);
    const std::string json = trace.toJson();
    EXPECT_NE(json.find("\"RSX FIFO\""), std::string::npos);       // thread name
    EXPECT_NE(json.find("starvation (slot 0x10)"), std::string::npos);
    EXPECT_NE(json.find("label 64 = 0x1"), std::string::npos);
    EXPECT_NE(json.find("fault: hang"), std::string::npos);
}

TEST(Observer, SeesFetchesDrawReadsAndLabelWrites) {
    struct Log : RsxObserver {
        std::mutex m;
        std::vector<std::pair<uint32_t, uint32_t>> fetches, reads;
        std::vector<std::tuple<uint32_t, uint32_t, LabelWriter>> labels;
        void onFetch(uint32_t io, uint32_t bytes) override {
            std::lock_guard l(m);
            fetches.emplace_back(io, bytes);
        }
        void onRead(Location, uint32_t off, uint32_t bytes) override {
            std::lock_guard l(m);
            reads.emplace_back(off, bytes);
        }
        void onLabelWrite(uint32_t i, uint32_t v, LabelWriter w) override {
            std::lock_guard l(m);
            labels.emplace_back(i, v, w);
        }
    } log;
    RsxConfig c = smallConfig();
    c.observer = &log;
    Fifo f(c);
    ASSERT_TRUE(emitVertexArray(f.w));
    ASSERT_TRUE(emitDraw(f.w, 6));
    ASSERT_TRUE(emitCommandLabel(f.w, 64, 2));
    ASSERT_TRUE(emitBackEndLabel(f.w, 65, 3));
    ASSERT_TRUE(f.w.call(0x800));
    const uint32_t afterCall = f.w.offset();
    ASSERT_TRUE(f.w.nop());
    auto s = f.sub(0x800);
    ASSERT_TRUE(s.ret());
    f.run();
    ASSERT_EQ(log.fetches.size(), 3u);  // main list up to the CALL, the sub-list, the rest after RETURN
    EXPECT_EQ(log.fetches[0].first, 0u);
    EXPECT_EQ(log.fetches[1].first, 0x800u);
    EXPECT_EQ(log.fetches[2], (std::pair<uint32_t, uint32_t>{afterCall, 4}));
    ASSERT_EQ(log.reads.size(), 1u);
    EXPECT_EQ(log.reads[0], (std::pair<uint32_t, uint32_t>{0, 6 * 12}));  // 6 float3 vertices
    ASSERT_EQ(log.labels.size(), 2u);
    EXPECT_EQ(log.labels[0], std::make_tuple(64u, 2u, LabelWriter::kCommand));
    EXPECT_EQ(log.labels[1], std::make_tuple(65u, 3u, LabelWriter::kBackEnd));
}
