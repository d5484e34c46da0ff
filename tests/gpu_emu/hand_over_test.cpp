// The hand-over of back-end work in batches (docs/GPU_EMU.md "Front end and back end"): a frame
// of chained blocks with a back-end fence per block does not wake the back end per block, the
// fences land in stream order, and a fence the front end holds is handed over before it waits
// and while it keeps executing.
#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "harness.h"

using namespace cf::gpu;
using namespace cf::gpu::test;

namespace {

// Every label write, in the order they became visible.
struct LabelLog : RsxObserver {
    std::mutex mutex;
    std::vector<std::pair<uint32_t, uint32_t>> writes;
    void onLabelWrite(uint32_t index, uint32_t value, LabelWriter writer) override {
        if (writer != LabelWriter::kBackEnd) return;
        std::lock_guard lk(mutex);
        writes.emplace_back(index, value);
    }
};

constexpr uint32_t kBlockBytes = 512;

// Block `b` at IO offset b * kBlockBytes: the fence of the block before it (label 64 + b % 128 =
// b), `draws` draws, NOPs, then a JUMP to the next block (or nothing after the last: put ends it).
uint32_t writeBlocks(Fifo& f, uint32_t blocks, uint32_t draws) {
    uint32_t end = 0;
    for (uint32_t b = 0; b < blocks; ++b) {
        auto w = f.sub(b * kBlockBytes, kBlockBytes / 4);
        EXPECT_TRUE(emitBackEndLabel(w, 64 + b % 128, b + 1));
        EXPECT_TRUE(emitVertexArray(w));
        for (uint32_t d = 0; d < draws; ++d) EXPECT_TRUE(emitDraw(w));
        if (b + 1 == blocks) {
            end = w.offset();
        } else {
            EXPECT_TRUE(w.nop(w.remaining() - 1));
            EXPECT_TRUE(w.jump((b + 1) * kBlockBytes));
        }
    }
    return end;
}

}  // namespace

TEST(HandOver, AFencePerBlockDoesNotWakeTheBackEndPerBlock) {
    constexpr uint32_t kBlocks = 128;
    LabelLog log;
    RsxConfig c = smallConfig();
    c.observer = &log;
    Fifo f(c);
    const uint32_t end = writeBlocks(f, kBlocks, 3);
    for (int frame = 0; frame < 3; ++frame) {
        const RsxCounters before = f.rsx.counters();
        f.rsx.setGetPut(0, end);
        ASSERT_EQ(f.finish(), WaitResult::kIdle) << (f.rsx.fault() ? f.rsx.fault()->message : "timeout");
        const RsxCounters after = f.rsx.counters();
        EXPECT_EQ(after.backEndLabelWrites - before.backEndLabelWrites, kBlocks);
        // 384 draws and 128 fences in 16384 words: a hand-over per 64 draws or 4096 words, plus
        // the one before going idle — at most 11. When each block's JUMP handed its ops over, a
        // frame took 128, each waking the back end if it slept.
        const uint64_t handOvers = after.backEndHandOvers - before.backEndHandOvers;
        EXPECT_LE(handOvers, 11u);
        EXPECT_GE(handOvers, 6u);  // 384 draws are at least 6 batches of 64
        EXPECT_LE(after.backEndWakeups - before.backEndWakeups, handOvers);
    }
    for (uint32_t b = 0; b < kBlocks; ++b) EXPECT_EQ(f.rsx.memory().readLabel(64 + b), b + 1);
    // Stream order, frame after frame.
    ASSERT_EQ(log.writes.size(), 3 * kBlocks);
    for (size_t i = 0; i < log.writes.size(); ++i) {
        const uint32_t b = static_cast<uint32_t>(i % kBlocks);
        EXPECT_EQ(log.writes[i], std::make_pair(64 + b, b + 1)) << "write " << i;
    }
}

// A fence in an earlier block than the slot the front end then spins on: an SPU that waits for
// the fence before it patches the slot must see it, or the two wait for each other.
TEST(HandOver, AFenceHeldAcrossBlocksLandsBeforeTheFrontEndSpins) {
    Fifo f;
    auto a = f.sub(0x0);
    ASSERT_TRUE(emitVertexArray(a));
    ASSERT_TRUE(emitDraw(a));  // pending work, so the fence is queued behind it
    ASSERT_TRUE(emitBackEndLabel(a, 70, 1));
    ASSERT_TRUE(a.jump(0x1000));
    auto b = f.sub(0x1000);
    ASSERT_TRUE(b.put(a::NV4097_SET_DEPTH_MASK{.enable = true}));
    const uint32_t slot = b.jumpToSelf();
    auto tail = f.sub(0x2000);
    ASSERT_TRUE(emitCommandLabel(tail, 71, 2));
    f.rsx.setPut(tail.offset());
    std::thread spu([&] {
        if (!eventually([&] { return f.rsx.memory().readLabel(70) == 1; })) return;
        std::atomic_ref<uint32_t>(f.word(slot)).store(cmdbuf::oldJumpWord(0x2000), std::memory_order_release);
    });
    spu.join();
    EXPECT_EQ(f.rsx.memory().readLabel(70), 1u) << "the fence was held while the front end spun";
    ASSERT_EQ(f.finish(), WaitResult::kIdle) << (f.rsx.fault() ? f.rsx.fault()->message : "timeout");
    EXPECT_EQ(f.rsx.memory().readLabel(71), 2u);
}

// A front end that never waits (a loop of commands) still hands a pending fence over: within a
// fetch batch's worth of words.
TEST(HandOver, AFenceLandsWhileTheFrontEndKeepsExecuting) {
    Fifo f;
    ASSERT_TRUE(emitVertexArray(f.w));
    ASSERT_TRUE(emitDraw(f.w));
    ASSERT_TRUE(emitBackEndLabel(f.w, 72, 5));
    ASSERT_TRUE(f.w.jump(0x1000));
    auto loop = f.sub(0x1000);
    ASSERT_TRUE(loop.put(a::NV4097_SET_DEPTH_MASK{.enable = true}));
    ASSERT_TRUE(loop.put(a::NV4097_SET_STENCIL_MASK{.mask = 0x33}));
    ASSERT_TRUE(loop.jump(0x1000));
    f.rsx.setPut(0x2000);
    EXPECT_TRUE(eventually([&] { return f.rsx.memory().readLabel(72) == 5; }));
    EXPECT_EQ(f.rsx.waitIdle(std::chrono::milliseconds(1)), WaitResult::kTimeout);  // still looping
    f.rsx.raiseHang("stop the loop");
    EXPECT_EQ(f.finish(), WaitResult::kFaulted);
    EXPECT_EQ(f.rsx.counters().draws, 1u);
}
