// The strategies and the checker on their own: labels are a plain array here, so each protocol
// step can be driven by hand (the RSX's part is played by the test).
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <thread>
#include <vector>

#include "allocator/allocator.h"
#include "allocator/checker.h"
#include "cmdbuf/decoder.h"

namespace cf::alloc {
namespace {

class ArrayLabels final : public FenceLabels {
public:
    uint32_t load(uint32_t i) const override { return m_l[i].load(std::memory_order_acquire); }
    void store(uint32_t i, uint32_t v) override { m_l[i].store(v, std::memory_order_release); }
    bool compareExchange(uint32_t i, uint32_t& e, uint32_t d) override { return m_l[i].compare_exchange_strong(e, d); }
private:
    std::array<std::atomic<uint32_t>, kLabelCount> m_l{};
};

AllocatorConfig fenced(uint32_t blocks, uint32_t bytes = 256) {
    AllocatorConfig c;
    c.blockBytes = bytes;
    c.blockCount = blocks;
    c.failWhenFull = true;
    return c;
}

TEST(FencedBlocks, ClaimsEachFreeBlockOnceThenFailsWhenFull) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(4), labels);
    a->initLabels();
    std::vector<int32_t> got;
    for (int i = 0; i < 4; ++i) {
        auto c = a->acquire(WriterId{}, nullptr, 8);
        ASSERT_TRUE(c.ok());
        got.push_back(c->block);
        EXPECT_EQ(labels.load(72 + static_cast<uint32_t>(c->block)), kFenceBusy);
    }
    EXPECT_EQ(got, (std::vector<int32_t>{0, 1, 2, 3}));
    EXPECT_FALSE(a->acquire(WriterId{}, nullptr, 8).ok());
    labels.store(72 + 2, kFenceFree);  // the RSX passed block 2's fence
    auto c = a->acquire(WriterId{}, nullptr, 8);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->block, 2);
    EXPECT_EQ(a->stats().reuses, 1u);
}

TEST(FencedBlocks, ConcurrentClaimersNeverShareABlock) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(6), labels);
    a->initLabels();
    std::array<std::atomic<int>, 6> owners{};
    std::atomic<int> bad{0};
    std::vector<std::thread> ts;
    for (int t = 0; t < 6; ++t)
        ts.emplace_back([&] {
            for (int i = 0; i < 2000; ++i) {
                auto c = a->acquire(WriterId{}, nullptr, 8);
                if (!c.ok()) continue;
                if (owners[static_cast<size_t>(c->block)].fetch_add(1) != 0) bad.fetch_add(1);
                owners[static_cast<size_t>(c->block)].fetch_sub(1);
                labels.store(72 + static_cast<uint32_t>(c->block), kFenceFree);  // the fence passes
            }
        });
    for (auto& t : ts) t.join();
    EXPECT_EQ(bad.load(), 0);
    EXPECT_GT(a->stats().claims, 6000u);
}

TEST(SubListWriter, ChainsBlocksWithJumpAndFenceFreeingThePreviousBlock) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(4, 64), labels);  // 16 words a block
    a->initLabels();
    SubListWriter w(*a, WriterId{});
    ASSERT_TRUE(w.begin().ok());
    for (int i = 0; i < 10; ++i) {
        ASSERT_TRUE(w.ensure(2).ok());
        ASSERT_TRUE(w.writer().putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0x3f000000u));
    }
    ASSERT_TRUE(w.finish().ok());
    ASSERT_GE(w.chunks(), 2u);
    const uint32_t* mem = static_cast<const uint32_t*>(a->regionHost());
    // Block 0 ends in a JUMP to block 1; block 1 starts with SET_SEMAPHORE_OFFSET(label 72) and
    // a back-end release of "free".
    bool sawJump = false;
    for (int i = 0; i < 16; ++i) sawJump |= mem[i] == cmdbuf::oldJumpWord(a->ioBase() + 64);
    EXPECT_TRUE(sawJump);
    EXPECT_EQ(mem[16 + 1], 72u * kLabelStride);
    EXPECT_EQ(mem[16 + 3], backEndArgument(kFenceFree));
    uint32_t tail[4];
    cmdbuf::CommandWriter tw(tail);
    a->writeListEpilogue(tw, w.lastChunk());
    EXPECT_EQ(tail[1], (72u + static_cast<uint32_t>(w.lastChunk().block)) * kLabelStride);
}

TEST(SubListWriter, EmbeddedDataIsJumpedOverAndLivesInTheBlock) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(4, 64), labels);  // 16 words a block
    a->initLabels();
    SubListWriter w(*a, WriterId{});
    ASSERT_TRUE(w.begin().ok());
    const uint32_t data[6] = {1, 2, 3, 4, 5, 6};
    auto at = w.embedData(data);
    ASSERT_TRUE(at.ok());
    // Two copies fit block 0; the third chains into block 1.
    auto at2 = w.embedData(std::span<const uint32_t>(data, 6));
    ASSERT_TRUE(at2.ok());
    auto at3 = w.embedData(std::span<const uint32_t>(data, 6));
    ASSERT_TRUE(at3.ok());
    ASSERT_TRUE(w.finish().ok());
    EXPECT_EQ(w.dataWords(), 18u);
    const uint32_t* mem = static_cast<const uint32_t*>(a->regionHost());
    for (uint32_t io : {*at, *at2, *at3}) {
        const uint32_t word = (io - a->ioBase()) / 4;
        // The word before the data is a JUMP to just after it; the data follows unchanged.
        EXPECT_EQ(mem[word - 1], cmdbuf::oldJumpWord(io + 24));
        for (uint32_t i = 0; i < 6; ++i) EXPECT_EQ(mem[word + i], data[i]);
    }
    EXPECT_GE(w.chunks(), 2u);  // three copies do not fit one block
    // Each embedded range stays inside one block.
    for (uint32_t io : {*at, *at2, *at3}) EXPECT_EQ((io - a->ioBase()) / 64, (io + 23 - a->ioBase()) / 64);
}

TEST(Ring, WritersTakeTurnsInSlotOrder) {
    ArrayLabels labels;
    AllocatorConfig c;
    c.kind = StrategyKind::kRing;
    c.blockBytes = 256;
    c.regionBytes = 4096;
    c.watchdog = std::chrono::milliseconds(50);
    auto a = CommandAllocator::create(c, labels);
    a->initLabels();
    WriterId second{0, 1, 1, false, 0};
    EXPECT_FALSE(a->acquire(second, nullptr, 8).ok());  // slot 0 has not written yet
    WriterId first{0, 0, 0, false, 0};
    auto c0 = a->acquire(first, nullptr, 8);
    ASSERT_TRUE(c0.ok());
    a->finishList(first, *c0, 10);
    auto c1 = a->acquire(second, nullptr, 8);
    ASSERT_TRUE(c1.ok());
    EXPECT_EQ(c1->io, c0->io + 40);  // right after slot 0's words
}

TEST(DoubleBuffer, FrameWaitsForTheFenceOfTheFrameTwoBefore) {
    ArrayLabels labels;
    AllocatorConfig c;
    c.kind = StrategyKind::kDoubleBuffer;
    c.blockBytes = 256;
    c.regionBytes = 8192;
    c.watchdog = std::chrono::milliseconds(20);
    auto a = CommandAllocator::create(c, labels);
    a->initLabels();
    EXPECT_TRUE(a->beginFrame(0).ok());
    EXPECT_TRUE(a->beginFrame(1).ok());
    EXPECT_FALSE(a->beginFrame(2).ok());  // frame 0's fence has not passed
    labels.store(c.frameLabel, 1);        // frame 0 done
    EXPECT_TRUE(a->beginFrame(2).ok());
}

TEST(ReuseChecker, ClaimWhileOwnedOrBeingReadIsAViolation) {
    ReuseChecker ch(0x100000, 256, 4);
    ClaimInfo a{WriterId{1, 2, 0, false, 0}, 0, 10}, b{WriterId{1, 5, 0, false, 3}, 0, 11};
    ch.onClaim(1, a);
    ch.onClaim(1, b);  // still owned by a
    EXPECT_EQ(ch.violationCount(), 1u);
    ch.onFetch(0x100000 + 256);  // RSX enters block 1
    ch.onClaim(1, a);            // being read
    EXPECT_EQ(ch.violationCount(), 2u);
    const auto v = ch.violations();
    ASSERT_EQ(v.size(), 2u);
    EXPECT_EQ(v[1].reason, Violation::Reason::kBeingRead);
    EXPECT_EQ(v[1].rsxIo, 0x100000u + 256);
    EXPECT_EQ(v[0].holder.writer.slot, 2u);
    EXPECT_NE(v[0].describe().find("block 1"), std::string::npos);
    ch.onFetch(0x40);            // back in the main list: the stream is done with block 1
    ch.onClaim(1, b);
    EXPECT_EQ(ch.violationCount(), 2u);
}

}  // namespace
}  // namespace cf::alloc
