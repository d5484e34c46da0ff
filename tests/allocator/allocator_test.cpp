// The strategies and the checker on their own: labels are a plain array here, so each protocol
// step can be driven by hand (the RSX's part is played by the test).
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <chrono>
#include <atomic>
#include <thread>
#include <vector>

#include "allocator/allocator.h"
#include "allocator/checker.h"
#include "cmdbuf/decoder.h"
#include "cmdbuf/gcm.h"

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
    // Every block once; the head (list 0) takes its reserve, blocks 0 and 1, only when the rest is busy.
    EXPECT_EQ(got, (std::vector<int32_t>{2, 3, 0, 1}));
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

// A claim looks first where this SPU's last claim ended, inside the blocks claimed before (the
// window); above the window it goes first fit, so the highest block claimed is still a block the
// workload needed: the peak does not grow while a lower block is free.
TEST(FencedBlocks, ClaimsStartWhereTheSpusLastClaimEndedAndThePeakStaysWhatWasNeeded) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(12), labels);
    a->initLabels();
    auto free = [&](int32_t b) { labels.store(72 + static_cast<uint32_t>(b), kFenceFree); };
    const WriterId spu0{0, 1, 1, false, 0, "a"}, spu1{0, 2, 2, false, 1, "b"};
    std::vector<int32_t> got;
    for (int i = 0; i < 4; ++i) {  // the window grows first fit: 2, 3, 4, 5
        auto c = a->acquire(i % 2 ? spu1 : spu0, nullptr, 8);
        ASSERT_TRUE(c.ok());
        got.push_back(c->block);
    }
    EXPECT_EQ(got, (std::vector<int32_t>{2, 3, 4, 5}));
    EXPECT_EQ(a->stats().peakBytes, 6u * 256);
    // The RSX frees 2, 3 and 5. SPU 0 last ended at 4: it looks at 5 first, not at 2 (first fit).
    free(2);
    free(3);
    free(5);
    auto c = a->acquire(spu0, nullptr, 8);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->block, 5);
    // SPU 1 ended at 3: it looks at 4 (busy), 5 (busy now), then round the window: 2.
    c = a->acquire(spu1, nullptr, 8);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->block, 2);
    // SPU 0 ended at the top of the window: round to 2 (busy), 3.
    c = a->acquire(spu0, nullptr, 8);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->block, 3);
    // The window is all busy: the next claim goes above it, and only then does the peak grow.
    EXPECT_EQ(a->stats().peakBytes, 6u * 256);
    c = a->acquire(spu1, nullptr, 8);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->block, 6);
    EXPECT_EQ(a->stats().peakBytes, 7u * 256);
}

// Six SPUs with hints, claiming and freeing in turn: never one block twice.
TEST(FencedBlocks, ConcurrentClaimersWithHintsNeverShareABlock) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(40), labels);
    a->initLabels();
    std::array<std::atomic<int>, 40> owners{};
    std::atomic<int> bad{0};
    std::vector<std::thread> ts;
    for (int t = 0; t < 6; ++t)
        ts.emplace_back([&, t] {
            const WriterId w{0, 1, 1, false, t, "w"};
            std::vector<int32_t> held;
            for (int i = 0; i < 3000; ++i) {
                auto c = a->acquire(w, nullptr, 8);
                if (c.ok()) {
                    if (owners[static_cast<size_t>(c->block)].fetch_add(1) != 0) bad.fetch_add(1);
                    held.push_back(c->block);
                }
                // Each SPU holds up to three blocks, then the oldest is fenced free.
                if (held.size() > 3 || (!c.ok() && !held.empty())) {
                    owners[static_cast<size_t>(held.front())].fetch_sub(1);
                    labels.store(72 + static_cast<uint32_t>(held.front()), kFenceFree);
                    held.erase(held.begin());
                }
            }
        });
    for (auto& t : ts) t.join();
    EXPECT_EQ(bad.load(), 0);
    EXPECT_GT(a->stats().claims, 6000u);
}

// The claim timer's conversion: its own cost reads as 0 ns, and a microsecond of ticks as about a
// microsecond (the ratio was calibrated against steady_clock); a spin of 2 ms measured with it
// agrees with steady_clock.
TEST(ClaimTimer, ConvertsTicksToNanosecondsWithItsOwnCostTakenOff) {
    const double perNs = ClaimTimer::ticksPerNs();
    ASSERT_GT(perNs, 0.0);
    EXPECT_GE(ClaimTimer::overheadTicks(), 0.0);
    EXPECT_EQ(ClaimTimer::toNs(static_cast<uint64_t>(ClaimTimer::overheadTicks())), 0u);
    const uint64_t us = static_cast<uint64_t>(ClaimTimer::overheadTicks() + 1000.0 * perNs);
    EXPECT_NEAR(static_cast<double>(ClaimTimer::toNs(us)), 1000.0, 2.0);
    const auto c0 = std::chrono::steady_clock::now();
    const uint64_t t0 = ClaimTimer::ticks();
    while (std::chrono::steady_clock::now() - c0 < std::chrono::milliseconds(2)) {
    }
    const uint64_t t1 = ClaimTimer::ticks();
    const double clockNs = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - c0).count();
    const double timerNs = static_cast<double>(t1 - t0) / perNs;
    EXPECT_GT(timerNs, 2e6 * 0.9);
    EXPECT_LT(timerNs, clockNs * 1.1 + 1e5);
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
    ASSERT_EQ(w.chunks(), 2u);
    const uint32_t* mem = static_cast<const uint32_t*>(a->regionHost());
    const uint32_t first = (w.startOffset() - a->ioBase()) / 4, second = (w.lastChunk().io - a->ioBase()) / 4;
    ASSERT_NE(first, second);
    // The first block ends in a JUMP to the second; the second starts with
    // SET_SEMAPHORE_OFFSET(the first block's label) and a back-end release of "free".
    bool sawJump = false;
    for (uint32_t i = 0; i < 16; ++i) sawJump |= mem[first + i] == cmdbuf::oldJumpWord(w.lastChunk().io);
    EXPECT_TRUE(sawJump);
    EXPECT_EQ(mem[second + 1], (72u + first / 16) * kLabelStride);
    EXPECT_EQ(mem[second + 3], backEndArgument(kFenceFree));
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
    auto at = w.embedData(data, 0);
    ASSERT_TRUE(at.ok());
    // Two copies fit block 0; the third chains into block 1.
    auto at2 = w.embedData(std::span<const uint32_t>(data, 6), 0);
    ASSERT_TRUE(at2.ok());
    auto at3 = w.embedData(std::span<const uint32_t>(data, 6), 0);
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
    WriterId second{0, 1, 1, false, 0, "second"};
    EXPECT_FALSE(a->acquire(second, nullptr, 8).ok());  // slot 0 has not written yet
    WriterId first{0, 0, 0, false, 0, "first"};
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

TEST(SubListWriter, EmbeddedDataSharesItsChunkWithItsConsumer) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(4, 128), labels);  // 32 words a block
    a->initLabels();
    SubListWriter w(*a, WriterId{});
    ASSERT_TRUE(w.begin().ok());
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(w.writer().putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0));  // 10 words
    const uint32_t data[4] = {1, 2, 3, 4};
    // 4 data words + JUMP + 18 consumer words + the tail do not fit the 22 words left of the first
    // block: the data moves to the next block, beside its consumer.
    auto at = w.embedData(data, 18);
    ASSERT_TRUE(at.ok()) << at.error().message();
    EXPECT_NE(*at / 128, w.startOffset() / 128);
    EXPECT_EQ(*at / 128, w.lastChunk().io / 128);
    for (int i = 0; i < 9; ++i) {
        ASSERT_TRUE(w.ensure(2).ok());
        ASSERT_TRUE(w.writer().putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0));
    }
    EXPECT_EQ(w.writer().offset() / 128, (*at) / 128) << "the consumer left the data's chunk";
    ASSERT_TRUE(w.finish().ok());
    EXPECT_EQ(w.chunks(), 2u);
}

TEST(SubListWriter, AGroupLargerThanABlockIsAnErrorNotACrash) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(4, 64), labels);
    a->initLabels();
    SubListWriter w(*a, WriterId{});
    ASSERT_TRUE(w.begin().ok());
    const Status s = w.ensure(100);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, ExitCode::kUsage);
    EXPECT_NE(s.error().message().find("does not fit in a block of 64 bytes"), std::string::npos);
    const uint32_t data[40] = {};
    EXPECT_FALSE(w.embedData(data, 0).ok());
    ASSERT_TRUE(w.finish().ok());  // what was written is still closed cleanly
}

TEST(SubListWriter, LinksEachChunkBehindTheTailOfThePreviousOne) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(4, 64), labels);
    a->initLabels();
    std::vector<uint32_t> main(8, 0);
    main[0] = cmdbuf::oldJumpWord(0);  // the slot: a JUMP to itself
    SubListWriter w(*a, WriterId{}, ListSlot{&main[0], &main[1], 4});
    ASSERT_TRUE(w.begin().ok());
    EXPECT_EQ(main[0], cmdbuf::oldJumpWord(0)) << "linked before its first chunk was complete";
    for (int i = 0; i < 10; ++i) {
        ASSERT_TRUE(w.ensure(2).ok());
        ASSERT_TRUE(w.writer().putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0));
    }
    // The first block is complete: the slot calls it, and its tail still jumps to itself (the
    // second is being written).
    ASSERT_EQ(w.chunks(), 2u);
    EXPECT_EQ(main[0], cmdbuf::callWord(w.startOffset()));
    const uint32_t* mem = static_cast<const uint32_t*>(a->regionHost());
    const uint32_t first = (w.startOffset() - a->ioBase()) / 4, secondIo = w.lastChunk().io;
    bool selfTail = false;
    for (uint32_t i = 0; i < 16; ++i) selfTail |= mem[first + i] == cmdbuf::oldJumpWord(w.startOffset() + 4 * i);
    EXPECT_TRUE(selfTail);
    ASSERT_TRUE(w.finish().ok());
    bool linked = false;
    for (uint32_t i = 0; i < 16; ++i) linked |= mem[first + i] == cmdbuf::oldJumpWord(secondIo);
    EXPECT_TRUE(linked);
    EXPECT_EQ(main[2], (72u + static_cast<uint32_t>(w.lastChunk().block)) * kLabelStride);  // the epilogue frees the last block
}

// A fenced allocator and a begun sub-list writer over it.
struct Writing {
    Writing(uint32_t blocks, uint32_t bytes, WriterId id = {})
        : a(CommandAllocator::create(fenced(blocks, bytes), labels)), w((a->initLabels(), *a), id) {
        EXPECT_TRUE(w.begin().ok());
    }
    ArrayLabels labels;
    std::unique_ptr<CommandAllocator> a;
    SubListWriter w;
};

// The stream a sub-list left in memory, followed from its first chunk through the JUMPs to its
// RETURN, decoding each chunk within its own bounds: a packet split across chunks would be a
// partial packet at a chunk's end. Returns the registers written, without the chain prologues.
struct Walked {
    std::vector<std::pair<cmdbuf::Method, uint32_t>> calls;
    std::vector<uint32_t> jumps;  // the chunk-boundary JUMP targets, in order
    bool partial = false, returned = false;
};
Walked walk(const CommandAllocator& a, uint32_t start, uint32_t chunkBytes) {
    struct V : cmdbuf::DecoderVisitor {
        Walked* out;
        bool jumped = false, ret = false;
        uint32_t target = 0;
        bool onMethod(size_t, const cmdbuf::MethodCall& c) {
            if (c.method != cmdbuf::Method::NV4097_SET_SEMAPHORE_OFFSET && c.method != cmdbuf::Method::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE)
                out->calls.emplace_back(c.method, c.value);
            return true;
        }
        void onJump(size_t, uint32_t t, bool) { jumped = true, target = t; }
        void onReturn(size_t) { ret = true; }
    };
    Walked w;
    const uint32_t* mem = static_cast<const uint32_t*>(const_cast<CommandAllocator&>(a).regionHost());
    uint32_t io = start;
    for (int chunks = 0; chunks < 64 && !w.returned && !w.partial; ++chunks) {
        const uint32_t chunkStart = io - (io - a.ioBase()) % chunkBytes;
        const std::span<const uint32_t> words(mem + (chunkStart - a.ioBase()) / 4, chunkBytes / 4);
        for (size_t at = (io - chunkStart) / 4; at < words.size();) {
            V v;
            v.out = &w;
            const size_t n = cmdbuf::decodePacket(words.subspan(at), v);
            if (n == 0) {
                w.partial = true;
                break;
            }
            at += n;
            if (v.ret) {
                w.returned = true;
                break;
            }
            if (v.jumped) {
                // A JUMP over embedded data stays in the chunk; the tail leaves it.
                if (v.target >= chunkStart && v.target < chunkStart + chunkBytes) {
                    at = (v.target - chunkStart) / 4;
                    continue;
                }
                w.jumps.push_back(v.target);
                io = v.target;
                break;
            }
        }
    }
    return w;
}

TEST(SubListWriter, APacketLargerThanWhatIsLeftChainsWholeBehindAJump) {
    Writing f(4, 64);  // 16 words a block: 15 for commands, the tail
    auto& a = f.a;
    SubListWriter& w = f.w;
    cmdbuf::CommandWriter& c = w.writer();
    for (int i = 0; i < 6; ++i) ASSERT_TRUE(c.putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0x100u + static_cast<uint32_t>(i)));
    EXPECT_EQ(w.chunks(), 1u);
    EXPECT_EQ(c.remaining(), 3u);
    // The viewport's scale is one 5-word packet: it does not fit the 3 words left and goes to block 1.
    ASSERT_TRUE(cmdbuf::gcm::setViewport(c, 0, 0, 64, 32));
    EXPECT_EQ(w.chunks(), 2u);
    ASSERT_TRUE(w.finish().ok());
    const uint32_t* mem = static_cast<const uint32_t*>(a->regionHost());
    const uint32_t block0 = (w.startOffset() - a->ioBase()) / 4, block1 = (w.lastChunk().io - a->ioBase()) / 4;
    // The first block ends with the tail right after its last command: a JUMP to the second.
    EXPECT_EQ(mem[block0 + 12], cmdbuf::oldJumpWord(w.lastChunk().io));
    // The second: the prologue that frees the first, then the packet, whole.
    EXPECT_EQ(mem[block1 + 1], (72u + block0 / 16) * kLabelStride);
    EXPECT_EQ(mem[block1 + 4], cmdbuf::methodHeader(cmdbuf::methodInfo(cmdbuf::Method::NV4097_SET_VIEWPORT_SCALE).address(0), 4));
    EXPECT_EQ(mem[block1 + 5], std::bit_cast<uint32_t>(32.0f));
    const Walked s = walk(*a, w.startOffset(), 64);
    EXPECT_FALSE(s.partial);
    EXPECT_TRUE(s.returned);
    ASSERT_EQ(s.jumps.size(), 1u);
    EXPECT_EQ(s.jumps[0], w.lastChunk().io);
    ASSERT_EQ(s.calls.size(), 6u + 8u);
    EXPECT_EQ(s.calls[5].second, 0x105u);
    EXPECT_EQ(s.calls[6].first, cmdbuf::Method::NV4097_SET_VIEWPORT_SCALE);
}

TEST(SubListWriter, PacketsOfEverySizeAreNeverSplitAcrossChunks) {
    for (uint32_t blockBytes : {192u, 256u, 1024u}) {
        Writing f(64, blockBytes);
        SubListWriter& w = f.w;
        cmdbuf::CommandWriter& c = w.writer();
        std::vector<std::pair<cmdbuf::Method, uint32_t>> expect;
        uint32_t value = 1;
        // Constant uploads of 1–24 words (two packets each) and single writes, in a pattern that
        // meets every remainder of the chunk.
        for (uint32_t i = 0; i < 200 && w.chunks() < 60; ++i) {
            const uint32_t n = 1 + (i * 7) % 24;
            std::vector<uint32_t> values(n);
            for (uint32_t& v : values) v = value++;
            ASSERT_TRUE(cmdbuf::gcm::setTransformConstants(c, i % 100, values)) << w.result(false).error().message();
            expect.emplace_back(cmdbuf::Method::NV4097_SET_TRANSFORM_CONSTANT_LOAD, i % 100);
            for (uint32_t v : values) expect.emplace_back(cmdbuf::Method::NV4097_SET_TRANSFORM_CONSTANT, v);
            ASSERT_TRUE(c.putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MAX, 0, value));
            expect.emplace_back(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MAX, value++);
        }
        ASSERT_TRUE(w.finish().ok());
        ASSERT_GT(w.chunks(), 3u);
        const Walked s = walk(*f.a, w.startOffset(), blockBytes);
        EXPECT_FALSE(s.partial) << "a packet crosses a chunk boundary (block of " << blockBytes << " bytes)";
        EXPECT_TRUE(s.returned);
        EXPECT_EQ(s.jumps.size(), w.chunks() - 1);
        EXPECT_EQ(s.calls, expect) << "block of " << blockBytes << " bytes";
    }
}

TEST(SubListWriter, AFailedChainFailsTheCommandAndTellsWhy) {
    Writing f(2, 64, WriterId{0, 0, 0, false, 0, "head"});  // two blocks, nobody frees them
    SubListWriter& w = f.w;
    cmdbuf::CommandWriter& c = w.writer();
    bool ok = true;
    for (int i = 0; i < 40 && ok; ++i) ok = c.putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0);
    EXPECT_FALSE(ok) << "wrote more than two blocks hold";
    const Status s = w.result(ok);
    ASSERT_FALSE(s.ok());
    EXPECT_FALSE(c.putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0)) << "wrote on after the list was closed";
    EXPECT_TRUE(w.finish().ok());  // already closed by the failed chain
    // A packet larger than a whole block is a usage error, reported the same way.
    Writing fb(4, 64);
    SubListWriter& w2 = fb.w;
    const uint32_t big[20] = {};
    EXPECT_FALSE(cmdbuf::gcm::setTransformConstants(w2.writer(), 0, big));
    const Status s2 = w2.result(false);
    ASSERT_FALSE(s2.ok());
    EXPECT_EQ(s2.error().code, ExitCode::kUsage);
    EXPECT_TRUE(w2.finish().ok());
}

// embed() reserves 4 words for the consumer, which writes 16.
void overgrowTheReservation() {
    Writing f(4, 64);
    const uint32_t data[2] = {1, 2};
    (void)f.w.embed(data, 4, [](cmdbuf::CommandWriter& c, uint32_t) {
        bool ok = true;
        for (int i = 0; i < 8; ++i) ok = ok && c.putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0);
        return ok;
    });
}

TEST(SubListWriterDeathTest, AConsumerOutgrowingItsReservationIsCaught) {
    EXPECT_DEATH(overgrowTheReservation(), "outgrew");
}

TEST(SubListWriter, AConsumerWithinItsReservationStaysBesideItsData) {
    Writing f(4, 128);  // 32 words a block
    SubListWriter& w = f.w;
    for (int i = 0; i < 14; ++i) ASSERT_TRUE(w.writer().putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0));
    const uint32_t data[2] = {7, 8};
    uint32_t dataIo = 0, consumerIo = 0;
    // 2 data words + JUMP + 6 consumer words do not fit the 3 left of the first block: all go to
    // the second.
    const Status s = w.embed(data, 6, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        dataIo = io;
        consumerIo = c.offset();
        return cmdbuf::gcm::setScissor(c, 0, 0, 8, 8) && c.putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MAX, 0, io);
    });
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(w.chunks(), 2u);
    const uint32_t second = w.lastChunk().io / 128;
    EXPECT_NE(second, w.startOffset() / 128);
    EXPECT_EQ(dataIo / 128, second);
    EXPECT_EQ(consumerIo / 128, second);
    // After the consumer the writer has the whole chunk again (18 words: 9 writes fit), then chains.
    for (int i = 0; i < 10; ++i) ASSERT_TRUE(w.writer().putRaw(cmdbuf::Method::NV4097_SET_DEPTH_BOUNDS_MIN, 0, 0));
    EXPECT_EQ(w.chunks(), 3u);
    ASSERT_TRUE(w.finish().ok());
}

TEST(FencedBlocks, TheReserveIsTheHeadsOnly) {
    ArrayLabels labels;
    auto a = CommandAllocator::create(fenced(4), labels);
    a->initLabels();
    const WriterId later{0, 3, 3, false, 0, "later"}, head{0, 0, 0, false, 1, "head"};
    std::vector<int32_t> got;
    for (int i = 0; i < 2; ++i) {
        auto c = a->acquire(later, nullptr, 8);
        ASSERT_TRUE(c.ok());
        got.push_back(c->block);
    }
    EXPECT_EQ(got, (std::vector<int32_t>{2, 3}));
    EXPECT_FALSE(a->acquire(later, nullptr, 8).ok()) << "a later list took the head's reserve";
    auto h = a->acquire(head, nullptr, 8);
    ASSERT_TRUE(h.ok());
    EXPECT_EQ(h->block, 0);
    // Lists 0..2 finish (in any order): list 3 becomes the head and may use the reserve.
    a->listFinished(2);
    a->listFinished(0);
    EXPECT_EQ(a->head(), 1u);
    a->listFinished(1);
    EXPECT_TRUE(a->isHead(later));
    auto r = a->acquire(later, nullptr, 8);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->block, 1);
}

ClaimInfo claim(uint32_t block, uint32_t slot, uint64_t number) {
    return ClaimInfo{WriterId{1, slot, slot, false, 0, "job"}, 0, number, static_cast<int32_t>(block), 0x100000 + block * 256, 256};
}

TEST(ReuseChecker, ClaimWhileOwnedOrBeingReadIsAViolation) {
    ReuseChecker ch(0x100000, 4 * 256);
    ch.onClaim(claim(1, 2, 10));
    ch.onClaim(claim(1, 5, 11));  // still owned by slot 2
    EXPECT_EQ(ch.violationCount(), 1u);
    ch.onFetch(0x100000 + 256, 0);  // RSX enters block 1
    ch.onClaim(claim(1, 2, 12));    // being read
    EXPECT_EQ(ch.violationCount(), 2u);
    const auto v = ch.violations();
    ASSERT_EQ(v.size(), 2u);
    EXPECT_EQ(v[1].reason, Violation::Reason::kBeingRead);
    EXPECT_EQ(v[1].rsxIo, 0x100000u + 256);
    EXPECT_EQ(v[0].holder.writer.slot, 2u);
    EXPECT_NE(v[0].describe().find("block 1"), std::string::npos);
    EXPECT_NE(v[0].describe().find("job 'job'"), std::string::npos);
    ch.onFetch(0x100000 + 256, 0);  // the RSX reads the new owner's list in block 1
    ch.onFetch(0x40, 0);            // back in the main list, no back-end work queued from block 1
    ch.onClaim(claim(1, 5, 13));
    EXPECT_EQ(ch.violationCount(), 2u);
}

TEST(ReuseChecker, ABlockIsReadableUntilTheBackEndFinishedWhatWasQueuedFromIt) {
    ReuseChecker ch(0x100000, 4 * 256);
    ch.onClaim(claim(0, 0, 1));
    ch.onFetch(0x100000, 10);   // the front end enters block 0 having queued 10 ops
    ch.onRead(0x100000 + 64, 48);  // a draw from block 0 reads its descriptor: fine
    ch.onFetch(0x40, 14);       // it leaves; ops 10..13 came from block 0
    ch.onRetire(12);
    ch.onRead(0x100000 + 64, 48);  // still fine: the back end is working on block 0's draws
    ch.onClaim(claim(0, 1, 2));    // too early: ops 12 and 13 may still read block 0
    EXPECT_EQ(ch.violationCount(), 1u);
    EXPECT_EQ(ch.violations().at(0).reason, Violation::Reason::kDraining);
    ch.onFetch(0x100000, 20);
    ch.onFetch(0x40, 20);
    ch.onRetire(20);
    ch.onClaim(claim(0, 2, 3));    // the back end is done: a legal reuse
    EXPECT_EQ(ch.violationCount(), 1u);
}

TEST(ReuseChecker, ABackEndReadOfFreedOrReclaimedMemoryIsAViolation) {
    ReuseChecker ch(0x100000, 4 * 256);
    ch.onClaim(claim(2, 0, 1));
    ch.onFetch(0x100000 + 512, 0);
    ch.onFetch(0x40, 3);
    ch.onRetire(3);
    // A draw queued later (op 4) reads block 2: the data outlived its memory.
    ch.onRead(0x100000 + 512 + 16, 32);
    ASSERT_EQ(ch.violationCount(), 1u);
    EXPECT_EQ(ch.violations()[0].reason, Violation::Reason::kReadAfterFree);
    EXPECT_NE(ch.violations()[0].describe().find("block 2"), std::string::npos);
    ch.onClaim(claim(2, 7, 2));
    ch.onRead(0x100000 + 512 + 16, 32);
    ASSERT_EQ(ch.violationCount(), 2u);
    EXPECT_EQ(ch.violations()[1].reason, Violation::Reason::kReadReclaimed);
    EXPECT_EQ(ch.violations()[1].claimer.writer.slot, 7u);
    ch.onRead(0x40, 16);  // outside the allocator's memory: not its business
    EXPECT_EQ(ch.violationCount(), 2u);
    EXPECT_EQ(ch.readsChecked(), 2u);
}

TEST(ReuseChecker, OverlappingChunksOfARegionAreTracked) {
    ReuseChecker ch(0x100000, 8192);
    ClaimInfo a{WriterId{0, 0, 0, false, 0, "a"}, 0, 1, -1, 0x100000, 1024};
    ch.onClaim(a);
    ch.onTrim(0x100000, 40);  // the ring gives back the unused end
    ClaimInfo b{WriterId{0, 1, 1, false, 0, "b"}, 0, 2, -1, 0x100000 + 40, 1024};
    ch.onClaim(b);
    EXPECT_EQ(ch.violationCount(), 0u);
    ClaimInfo c{WriterId{0, 2, 2, false, 0, "c"}, 0, 3, -1, 0x100000 + 1000, 512};
    ch.onClaim(c);  // overlaps b
    EXPECT_EQ(ch.violationCount(), 1u);
    EXPECT_NE(ch.violations()[0].describe().find("chunk at IO 0x1003e8"), std::string::npos);
}

}  // namespace
}  // namespace cf::alloc
