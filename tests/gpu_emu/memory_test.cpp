#include "gpu_emu/memory.h"

#include <cstdlib>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

using namespace cf::gpu;

namespace {
struct Aligned {
    explicit Aligned(size_t bytes) : p(static_cast<uint8_t*>(std::aligned_alloc(4096, bytes)), &std::free) {}
    std::unique_ptr<uint8_t, decltype(&std::free)> p;
};
}  // namespace

TEST(RsxMemory, LocalMemoryIsBoundsChecked) {
    RsxMemory m(1 << 20);
    EXPECT_NE(m.translate(Location::kLocal, 0, 1 << 20), nullptr);
    EXPECT_NE(m.translate(Location::kLocal, (1 << 20) - 4, 4), nullptr);
    EXPECT_EQ(m.translate(Location::kLocal, (1 << 20) - 4, 5), nullptr);
    EXPECT_EQ(m.translate(Location::kLocal, 0xFFFFFFFFu, 2), nullptr);  // no wrap-around
    const std::byte data[4] = {std::byte{1}, std::byte{2}, std::byte{3}, std::byte{4}};
    EXPECT_TRUE(m.writeLocal(16, data));
    EXPECT_FALSE(m.writeLocal((1 << 20) - 2, data));
    std::byte back[4];
    EXPECT_TRUE(m.readLocal(16, back));
    EXPECT_EQ(back[3], std::byte{4});
}

TEST(RsxMemory, DefaultLocalMemoryIsCommittedLazily) {
    RsxMemory m(size_t{256} << 20);  // reserving 256 MiB must be cheap
    EXPECT_EQ(m.localSize(), size_t{256} << 20);
    EXPECT_NE(m.translate(Location::kLocal, (256u << 20) - 16, 16), nullptr);
}

TEST(RsxMemory, MainMemoryMapsIn1MiBPages) {
    RsxMemory m(1 << 20);
    Aligned a(2 << 20), b(1 << 20);
    EXPECT_FALSE(m.mapMainMemory(0x1000, a.p.get(), 1 << 20).ok());   // offset not on a page
    EXPECT_FALSE(m.mapMainMemory(0, a.p.get(), 4096).ok());            // size not whole pages
    EXPECT_FALSE(m.mapMainMemory(0, a.p.get() + 4, 1 << 20).ok());     // host not 16-byte aligned
    ASSERT_TRUE(m.mapMainMemory(0x100000, a.p.get(), 2 << 20).ok());
    cf::Status overlap = m.mapMainMemory(0x200000, b.p.get(), 1 << 20);
    ASSERT_FALSE(overlap.ok());
    EXPECT_NE(overlap.error().message().find("overlaps"), std::string::npos);
    ASSERT_TRUE(m.mapMainMemory(0x400000, b.p.get(), 1 << 20).ok());

    EXPECT_EQ(m.translateIo(0x100000, 4), a.p.get());
    EXPECT_EQ(m.translateIo(0x2FFFFC, 4), a.p.get() + 0x1FFFFC);
    EXPECT_EQ(m.translateIo(0x2FFFFC, 8), nullptr);   // runs off the region
    EXPECT_EQ(m.translateIo(0x300000, 4), nullptr);   // unmapped page
    EXPECT_EQ(m.translateIo(0x0, 4), nullptr);
    EXPECT_EQ(m.translateIo(0x400010, 4), b.p.get() + 0x10);
    EXPECT_EQ(m.translateIo(0xFFFFFFF0u, 4), nullptr);  // beyond the IO space
    EXPECT_EQ(m.ioContiguousBytes(0x2FFFF0), 16u);
    EXPECT_EQ(m.ioContiguousBytes(0x300000), 0u);
}

TEST(RsxMemory, LabelsAndReports) {
    RsxMemory m(1 << 20);
    EXPECT_EQ(kLabelCount, 256u);
    EXPECT_TRUE(RsxMemory::validLabelOffset(64 * 16));
    EXPECT_FALSE(RsxMemory::validLabelOffset(64 * 16 + 4));
    EXPECT_FALSE(RsxMemory::validLabelOffset(4096));
    m.writeLabel(70, 0xABCD);
    EXPECT_EQ(m.readLabel(70), 0xABCDu);
    EXPECT_EQ(m.labelAt(70 * 16).load(), 0xABCDu);
    EXPECT_TRUE(m.labelsWritten()[70]);
    EXPECT_FALSE(m.labelsWritten()[71]);

    EXPECT_TRUE(RsxMemory::validReportOffset(0x7FF0));
    EXPECT_FALSE(RsxMemory::validReportOffset(0x8000));
    m.writeReport(0x40, {1234, 56, 0});
    EXPECT_EQ(m.readReport(0x40), (ReportEntry{1234, 56, 0}));
    EXPECT_TRUE(m.reportsWritten()[4]);
}
