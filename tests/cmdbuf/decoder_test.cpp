// The decoder on truncated packets, count-0 headers and garbage: it never reads outside the
// span it is given (this test also runs under AddressSanitizer in CI, on exact-size buffers).
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "cmdbuf/decoder.h"
#include "cmdbuf/writer.h"

using namespace cmdbuf;

namespace {

struct Record : DecoderVisitor {
    std::vector<std::string> log;
    void onNop(size_t at, uint32_t) { log.push_back("nop@" + std::to_string(at)); }
    bool onMethod(size_t at, const MethodCall& c) {
        log.push_back(std::string(methodInfo(c.method).name) + "[" + std::to_string(c.index) + "]@" + std::to_string(at));
        return true;
    }
    bool onUnknownMethod(size_t at, uint32_t a, uint32_t) {
        log.push_back("unknown:" + std::to_string(a) + "@" + std::to_string(at));
        return true;
    }
    void onJump(size_t, uint32_t t, bool n) { log.push_back((n ? "jumpnew:" : "jump:") + std::to_string(t)); }
    void onCall(size_t, uint32_t t) { log.push_back("call:" + std::to_string(t)); }
    void onReturn(size_t) { log.push_back("return"); }
    void onInvalid(size_t, uint32_t) { log.push_back("invalid"); }
};

// Decodes from a heap copy of exactly `words.size()` words, so ASan catches any over-read.
size_t decodeExact(const std::vector<uint32_t>& words, Record& r) {
    std::unique_ptr<uint32_t[]> copy(new uint32_t[words.size()]);
    std::copy(words.begin(), words.end(), copy.get());
    return decodePacket(std::span<const uint32_t>(copy.get(), words.size()), r);
}

}  // namespace

TEST(Decoder, EmptyInputConsumesNothing) {
    Record r;
    EXPECT_EQ(decodePacket(std::span<const uint32_t>{}, r), 0u);
    EXPECT_TRUE(r.log.empty());
}

TEST(Decoder, PartialPacketReturnsZeroAndCallsNothing) {
    Record r;
    // A 4-word header with only 2 data words present.
    EXPECT_EQ(decodeExact({methodHeader(0x1F00, 4), 1, 2}, r), 0u);
    EXPECT_TRUE(r.log.empty());
    EXPECT_EQ(decodeExact({methodHeader(0x1F00, 4)}, r), 0u);
    EXPECT_TRUE(r.log.empty());
    // With all words present it decodes.
    EXPECT_EQ(decodeExact({methodHeader(0x1F00, 4), 1, 2, 3, 4}, r), 5u);
    EXPECT_EQ(r.log.size(), 4u);
    EXPECT_EQ(r.log[3], "NV4097_SET_TRANSFORM_CONSTANT[3]@4");
}

TEST(Decoder, CountZeroHeadersAreNops) {
    Record r;
    EXPECT_EQ(decodeExact({0x00000000u}, r), 1u);
    EXPECT_EQ(decodeExact({methodHeader(0x0384, 0)}, r), 1u);
    EXPECT_EQ(decodeExact({nonIncreasingHeader(0x1814, 0)}, r), 1u);
    EXPECT_EQ(r.log, (std::vector<std::string>{"nop@0", "nop@0", "nop@0"}));
}

TEST(Decoder, NonIncreasingRepeatsTheRegister) {
    Record r;
    EXPECT_EQ(decodeExact({nonIncreasingHeader(0x1814, 2), 0xFF000000u, 0xFF000100u}, r), 3u);
    EXPECT_EQ(r.log, (std::vector<std::string>{"NV4097_DRAW_ARRAYS[0]@1", "NV4097_DRAW_ARRAYS[0]@2"}));
}

TEST(Decoder, FlowWords) {
    Record r;
    for (uint32_t w : {oldJumpWord(0x40), newJumpWord(0x80), callWord(0xC0), kReturnWord, 0x00010000u})
        EXPECT_EQ(decodeExact({w}, r), 1u);
    EXPECT_EQ(r.log, (std::vector<std::string>{"jump:64", "jumpnew:128", "call:192", "return", "invalid"}));
}

TEST(Decoder, UnknownMethodsAreReportedNotDropped) {
    Record r;
    EXPECT_EQ(decodeExact({methodHeader(0x0390, 1), 7}, r), 2u);  // 0x390: no RSX method
    EXPECT_EQ(r.log, (std::vector<std::string>{"unknown:912@1"}));
}

TEST(Decoder, ChannelMethodsWorkOnEverySubchannel) {
    Record r;
    EXPECT_EQ(decodeExact({methodHeader(0xC068, 1), 5}, r), 2u);  // subchannel 6, offset 0x68
    EXPECT_EQ(r.log, (std::vector<std::string>{"NV406E_SEMAPHORE_ACQUIRE[0]@1"}));
}

TEST(Decoder, VisitorCanStopMidPacket) {
    struct StopAtSecond : DecoderVisitor {
        int seen = 0;
        bool onMethod(size_t, const MethodCall&) { return ++seen < 2; }
    } v;
    const std::vector<uint32_t> words = {methodHeader(0x1F00, 4), 1, 2, 3, 4};
    EXPECT_EQ(decodePacket(words, v), 3u);  // header + two data words
    EXPECT_EQ(v.seen, 2);
}

TEST(Decoder, AddressesWrapInsideTheMethodSpace) {
    Record r;
    // An increasing packet running off the top of the 16-bit register space wraps (masking), it
    // does not index outside the register table.
    EXPECT_EQ(decodeExact({methodHeader(0xFFFC, 2), 1, 2}, r), 3u);
    ASSERT_EQ(r.log.size(), 2u);
    EXPECT_EQ(r.log[1], "NV4097_SET_OBJECT[0]@2");
}

// Garbage: thousands of random streams of random lengths, decoded to the end. Every step
// consumes 1..2048 words or reports a partial packet, and never reads outside the buffer.
TEST(Decoder, RandomStreamsNeverOverRead) {
    std::mt19937 rng(42);
    for (int stream = 0; stream < 5000; ++stream) {
        const size_t n = rng() % 64;
        std::unique_ptr<uint32_t[]> words(new uint32_t[n]);
        for (size_t i = 0; i < n; ++i) {
            // Mix plain garbage with plausible headers so long packets and flow words appear.
            const uint32_t kind = rng() % 4;
            words[i] = kind == 0 ? static_cast<uint32_t>(rng())
                     : kind == 1 ? methodHeader(rng() & 0xFFFC, rng() % 8)
                     : kind == 2 ? (rng() & ~3u) | (rng() % 3)
                                 : rng() % 0x2000;
        }
        DecoderVisitor v;
        size_t at = 0;
        while (at < n) {
            const size_t used = decodePacket(std::span<const uint32_t>(words.get() + at, n - at), v, at);
            if (used == 0) break;  // partial packet at the end
            ASSERT_LE(used, n - at);
            ASSERT_LE(used, size_t{kMaxPacketCount + 1});
            at += used;
        }
    }
}
