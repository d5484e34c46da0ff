#include <vector>

#include <gtest/gtest.h>

#include "cmdbuf/writer.h"

using namespace cmdbuf;

TEST(Writer, EncodesTypedCalls) {
    std::vector<uint32_t> buf(8, 0xDEADBEEF);
    CommandWriter w(buf);
    ASSERT_TRUE(w.put(args::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.25f}));
    ASSERT_TRUE(w.put(args::NV4097_SET_TEXTURE_OFFSET{.offset = 0x4000}, 3));
    EXPECT_EQ(w.size(), 4u);
    EXPECT_EQ(buf[0], 0x00040384u);
    EXPECT_EQ(buf[1], 0x3E800000u);
    EXPECT_EQ(buf[2], 0x00041A60u);
    EXPECT_EQ(buf[3], 0x00004000u);
    EXPECT_EQ(buf[4], 0xDEADBEEFu);  // untouched
}

TEST(Writer, RefusesToOverflowAndWritesNothing) {
    std::vector<uint32_t> buf(4, 0xDEADBEEF);
    // Give the writer only the first three words; the fourth is a canary.
    CommandWriter w(std::span<uint32_t>(buf).first(3));
    ASSERT_TRUE(w.put(args::NV4097_SET_DEPTH_TEST_ENABLE{.enable = true}));
    EXPECT_EQ(w.remaining(), 1u);
    EXPECT_FALSE(w.fits(CommandWriter::wordsForMethod()));
    EXPECT_FALSE(w.put(args::NV4097_SET_DEPTH_MASK{.enable = true}));  // needs 2, has 1
    EXPECT_TRUE(w.overflowed());
    EXPECT_EQ(w.size(), 2u);
    EXPECT_EQ(buf[2], 0xDEADBEEFu);
    EXPECT_EQ(buf[3], 0xDEADBEEFu);
    const uint32_t values[4] = {1, 2, 3, 4};
    EXPECT_FALSE(w.putArray(Method::NV4097_SET_TRANSFORM_CONSTANT, 0, values));
    EXPECT_EQ(buf[2], 0xDEADBEEFu);
    // A single flow word still fits exactly.
    EXPECT_TRUE(w.jump(0x200));
    EXPECT_EQ(w.remaining(), 0u);
    EXPECT_FALSE(w.ret());
    EXPECT_FALSE(w.nop());
    EXPECT_EQ(w.jumpToSelf(), ~0u);
    EXPECT_EQ(buf[3], 0xDEADBEEFu);
}

TEST(Writer, ZeroCapacityWriterWritesNothing) {
    CommandWriter w(std::span<uint32_t>{});
    EXPECT_FALSE(w.putWord(0));
    EXPECT_TRUE(w.overflowed());
}

TEST(Writer, SplitsLongPacketsAt2047Words) {
    EXPECT_EQ(CommandWriter::wordsForData(1), 2u);
    EXPECT_EQ(CommandWriter::wordsForData(2047), 2048u);
    EXPECT_EQ(CommandWriter::wordsForData(2048), 2050u);
    std::vector<uint32_t> values(3000, 0x12345678);
    std::vector<uint32_t> buf(CommandWriter::wordsForData(values.size()));
    CommandWriter w(buf);
    ASSERT_TRUE(w.putNonIncreasing(Method::NV4097_INLINE_ARRAY, 0, values));
    EXPECT_EQ(w.remaining(), 0u);
    EXPECT_EQ(buf[0], nonIncreasingHeader(0x1818, 2047));
    EXPECT_EQ(buf[2048], nonIncreasingHeader(0x1818, 3000 - 2047));
}

TEST(Writer, ArrayRunsContinueAcrossRegisters) {
    std::vector<uint32_t> buf(5);
    CommandWriter w(buf);
    const float xyzw[4] = {640.f, 360.f, 0.5f, 0.f};
    uint32_t words[4];
    for (int i = 0; i < 4; ++i) words[i] = std::bit_cast<uint32_t>(xyzw[i]);
    ASSERT_TRUE(w.putArray(Method::NV4097_SET_VIEWPORT_OFFSET, 0, words));
    EXPECT_EQ(buf[0], methodHeader(0x0A20, 4));
    EXPECT_EQ(buf[4], std::bit_cast<uint32_t>(0.f));
}

TEST(Writer, OffsetsAreRsxIoOffsets) {
    std::vector<uint32_t> buf(4);
    CommandWriter w(buf, 0x1000);
    ASSERT_TRUE(w.nop(2));
    EXPECT_EQ(w.offset(), 0x1008u);
    EXPECT_EQ(w.jumpToSelf(), 0x1008u);
    EXPECT_EQ(buf[2], 0x20001008u);
    ASSERT_TRUE(w.call(0x2000));
    EXPECT_EQ(buf[3], 0x00002002u);
}

TEST(WriterDeathTest, IndexOutsideTheMethodIsAProgrammerError) {
    std::vector<uint32_t> buf(4);
    CommandWriter w(buf);
    EXPECT_DEATH((void)w.putRaw(Method::NV4097_SET_TEXTURE_OFFSET, 16, 0), "CHECK failed");
}
