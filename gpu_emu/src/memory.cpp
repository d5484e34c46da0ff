#include "gpu_emu/memory.h"

#include <sys/mman.h>

#include <cstring>
#include <string>

namespace cf::gpu {

RsxMemory::RsxMemory(size_t localBytes) : m_ioPages(kIoSpaceSize / kIoPageSize, -1) {
    CHECK_GT(localBytes, 0u);
    CHECK_LE(localBytes, size_t{1} << 32);
    // MAP_NORESERVE: pages are committed on first touch, so 256 MiB costs nothing until used.
    void* p = ::mmap(nullptr, localBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    CHECK_MSG(p != MAP_FAILED, "cannot reserve " << localBytes << " bytes of RSX local memory");
    m_local = static_cast<uint8_t*>(p);
    m_localSize = localBytes;
}

RsxMemory::~RsxMemory() { ::munmap(m_local, m_localSize); }

cf::Status RsxMemory::mapMainMemory(uint32_t ioOffset, void* host, size_t bytes) {
    const std::string where = "IO offset " + std::to_string(ioOffset);
    if (ioOffset % kIoPageSize != 0 || bytes % kIoPageSize != 0 || bytes == 0)
        return cf::Error{"cannot map main memory", where, "offset and size must be non-zero multiples of 1 MiB"};
    if (reinterpret_cast<uintptr_t>(host) % 16 != 0)
        return cf::Error{"cannot map main memory", where, "host memory must be 16-byte aligned"};
    if (uint64_t{ioOffset} + bytes > kIoSpaceSize)
        return cf::Error{"cannot map main memory", where, "range runs past the 512 MiB IO space"};
    const uint32_t first = ioOffset / kIoPageSize, count = static_cast<uint32_t>(bytes / kIoPageSize);
    for (uint32_t p = first; p < first + count; ++p)
        if (m_ioPages[p] >= 0) return cf::Error{"cannot map main memory", where, "range overlaps an existing mapping"};
    CHECK_LT(m_regions.size(), size_t{INT16_MAX});
    m_regions.push_back({ioOffset, bytes, static_cast<uint8_t*>(host)});
    for (uint32_t p = first; p < first + count; ++p) m_ioPages[p] = static_cast<int16_t>(m_regions.size() - 1);
    return {};
}

void RsxMemory::unmapAll() {
    m_regions.clear();
    std::fill(m_ioPages.begin(), m_ioPages.end(), int16_t{-1});
}

const RsxMemory::Region* RsxMemory::regionOf(uint32_t ioOffset) const {
    if (ioOffset >= kIoSpaceSize) return nullptr;
    const int16_t r = m_ioPages[ioOffset / kIoPageSize];
    return r < 0 ? nullptr : &m_regions[static_cast<size_t>(r)];
}

const uint8_t* RsxMemory::translate(Location location, uint32_t offset, size_t bytes) const {
    if (location == Location::kLocal) {
        if (offset > m_localSize || bytes > m_localSize - offset) return nullptr;
        return m_local + offset;
    }
    if (location != Location::kMain) return nullptr;
    const Region* r = regionOf(offset);
    if (!r) return nullptr;
    const size_t rel = offset - r->ioOffset;
    if (bytes > r->bytes - rel) return nullptr;
    return r->host + rel;
}

uint8_t* RsxMemory::translate(Location location, uint32_t offset, size_t bytes) {
    return const_cast<uint8_t*>(static_cast<const RsxMemory*>(this)->translate(location, offset, bytes));
}

size_t RsxMemory::ioContiguousBytes(uint32_t ioOffset) const {
    const Region* r = regionOf(ioOffset);
    return r ? r->bytes - (ioOffset - r->ioOffset) : 0;
}

bool RsxMemory::writeLocal(uint32_t offset, std::span<const std::byte> data) {
    uint8_t* p = translate(Location::kLocal, offset, data.size());
    if (!p) return false;
    std::memcpy(p, data.data(), data.size());
    return true;
}

bool RsxMemory::readLocal(uint32_t offset, std::span<std::byte> out) const {
    const uint8_t* p = translate(Location::kLocal, offset, out.size());
    if (!p) return false;
    std::memcpy(out.data(), p, out.size());
    return true;
}

uint32_t RsxMemory::readLabel(uint32_t index) const {
    CHECK_LT(index, kLabelCount);
    return m_labels[index * (kLabelStride / 4)].load(std::memory_order_acquire);
}

void RsxMemory::writeLabel(uint32_t index, uint32_t value) {
    CHECK_LT(index, kLabelCount);
    m_labels[index * (kLabelStride / 4)].store(value, std::memory_order_release);
    m_labelWritten[index].store(true, std::memory_order_relaxed);
}

std::atomic<uint32_t>& RsxMemory::labelAt(uint32_t offset) {
    CHECK(validLabelOffset(offset));
    m_labelWritten[offset / kLabelStride].store(true, std::memory_order_relaxed);
    return m_labels[offset / 4];
}

std::bitset<kLabelCount> RsxMemory::labelsWritten() const {
    std::bitset<kLabelCount> b;
    for (uint32_t i = 0; i < kLabelCount; ++i) b[i] = m_labelWritten[i].load(std::memory_order_relaxed);
    return b;
}

ReportEntry RsxMemory::readReport(uint32_t offset) const {
    CHECK(validReportOffset(offset));
    const AtomicReport& r = m_reports[offset / kReportStride];
    ReportEntry e;
    e.value = r.value.load(std::memory_order_acquire);
    e.timestamp = r.timestamp.load(std::memory_order_relaxed);
    e.pad = r.pad.load(std::memory_order_relaxed);
    return e;
}

void RsxMemory::writeReport(uint32_t offset, const ReportEntry& e) {
    CHECK(validReportOffset(offset));
    AtomicReport& r = m_reports[offset / kReportStride];
    r.timestamp.store(e.timestamp, std::memory_order_relaxed);
    r.pad.store(e.pad, std::memory_order_relaxed);
    r.value.store(e.value, std::memory_order_release);
    m_reportWritten[offset / kReportStride].store(true, std::memory_order_relaxed);
}

std::bitset<kReportCount> RsxMemory::reportsWritten() const {
    std::bitset<kReportCount> b;
    for (uint32_t i = 0; i < kReportCount; ++i) b[i] = m_reportWritten[i].load(std::memory_order_relaxed);
    return b;
}

}  // namespace cf::gpu
