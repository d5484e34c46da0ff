// The emulated RSX's memory as the SPUs, the PPU and the RSX see it.
//
//   local memory   the RSX's own 256 MiB (size configurable), committed lazily by the host OS
//   IO space       main-memory regions mapped in 1 MiB pages, as cellGcmMapMainMemory and the
//                  gcm offset table do; command buffers (the FIFO) live here
//   labels         the 4 KB semaphore area: 256 labels of 16 bytes (libgcm label i at 0x10·i;
//                  user labels 64–255), the word at the start of each is the label's value
//   reports        2048 entries of {u64 timestamp, u32 value, u32 pad} (REPORT_LOCATION_LOCAL)
//
// Addresses in commands are (location, offset) pairs as on the RSX. Every access is bounds
// checked: translate() returns nullptr for a range outside the memory, and the command processor
// turns that into a GPU fault, never a host crash. All values are host-endian (the simulator
// does not emulate the PS3's big-endian byte order; see docs/GPU_EMU.md).
//
// Threading: labels and report entries are atomics, safe to read and write from any thread
// (SPU jobs poll fences while the RSX writes them). Local memory and mapped main memory are plain
// bytes: the host must not write a range while the RSX may read it — the fences exist for that.
// Mapping main memory is not thread-safe with a running FIFO: map before kicking.
#pragma once

#include <array>
#include <atomic>
#include <bitset>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "common/error.h"

namespace cf::gpu {

enum class Location : uint32_t { kLocal = 0, kMain = 1 };

inline constexpr uint32_t kIoPageSize = 1u << 20;
inline constexpr uint32_t kIoSpaceSize = 1u << 29;           // 512 MiB of IO offsets (28:0)
inline constexpr uint32_t kLabelAreaBytes = 4096;
inline constexpr uint32_t kLabelStride = 16;
inline constexpr uint32_t kLabelCount = kLabelAreaBytes / kLabelStride;  // 256
inline constexpr uint32_t kFirstUserLabel = 64;
inline constexpr uint32_t kReportCount = 2048;
inline constexpr uint32_t kReportStride = 16;
inline constexpr uint32_t kReportAreaBytes = kReportCount * kReportStride;
// REPORT_LOCATION_MAIN reports live at IO offset 0x0E000000 + offset (RPCS3 rsx_methods).
inline constexpr uint32_t kMainReportIoBase = 0x0E000000;

struct ReportEntry {
    uint64_t timestamp = 0;  // GPU time in ns (the timing model's clock)
    uint32_t value = 0;
    uint32_t pad = 0;
    bool operator==(const ReportEntry&) const = default;
};

class RsxMemory {
public:
    explicit RsxMemory(size_t localBytes);
    ~RsxMemory();
    RsxMemory(const RsxMemory&) = delete;
    RsxMemory& operator=(const RsxMemory&) = delete;

    size_t localSize() const { return m_localSize; }

    // Maps `bytes` of host memory at `host` to IO offsets [ioOffset, ioOffset + bytes). Both
    // ioOffset and bytes must be multiples of 1 MiB, host must be 16-byte aligned, and the range
    // must not overlap an existing mapping. The memory must outlive the mapping.
    cf::Status mapMainMemory(uint32_t ioOffset, void* host, size_t bytes);
    void unmapAll();

    // A host pointer to [offset, offset + bytes) at `location`, or nullptr when any byte of the
    // range is outside the memory (or, for main memory, outside one mapped region).
    uint8_t* translate(Location location, uint32_t offset, size_t bytes);
    const uint8_t* translate(Location location, uint32_t offset, size_t bytes) const;
    uint8_t* translateIo(uint32_t ioOffset, size_t bytes) { return translate(Location::kMain, ioOffset, bytes); }
    // Bytes from `ioOffset` to the end of its mapped region (0 when unmapped).
    size_t ioContiguousBytes(uint32_t ioOffset) const;

    // The PPU's uploads into local memory; false (nothing written) when out of range.
    bool writeLocal(uint32_t offset, std::span<const std::byte> data);
    bool readLocal(uint32_t offset, std::span<std::byte> out) const;

    // Labels, by index 0..255. Reads acquire, writes release (what a fence needs).
    uint32_t readLabel(uint32_t index) const;
    void writeLabel(uint32_t index, uint32_t value);
    // By byte offset in the semaphore area (as SEMAPHORE_OFFSET carries it): 16-byte aligned,
    // below 4096.
    static bool validLabelOffset(uint32_t offset) { return offset < kLabelAreaBytes && offset % kLabelStride == 0; }
    std::atomic<uint32_t>& labelAt(uint32_t offset);
    // Which labels have been written since construction (by the RSX or the host).
    std::bitset<kLabelCount> labelsWritten() const;

    // Report entries in the local report area, by byte offset (16-byte aligned, < 32 KiB).
    static bool validReportOffset(uint32_t offset) { return offset < kReportAreaBytes && offset % kReportStride == 0; }
    ReportEntry readReport(uint32_t offset) const;
    void writeReport(uint32_t offset, const ReportEntry& e);
    std::bitset<kReportCount> reportsWritten() const;

private:
    struct Region {
        uint32_t ioOffset;
        size_t bytes;
        uint8_t* host;
    };
    struct AtomicReport {
        std::atomic<uint64_t> timestamp{0};
        std::atomic<uint32_t> value{0};
        std::atomic<uint32_t> pad{0};
    };

    const Region* regionOf(uint32_t ioOffset) const;

    uint8_t* m_local = nullptr;
    size_t m_localSize = 0;
    std::vector<Region> m_regions;
    std::vector<int16_t> m_ioPages;  // IO page -> region index, -1 when unmapped
    std::array<std::atomic<uint32_t>, kLabelAreaBytes / 4> m_labels{};
    std::array<std::atomic<bool>, kLabelCount> m_labelWritten{};
    std::array<AtomicReport, kReportCount> m_reports{};
    std::array<std::atomic<bool>, kReportCount> m_reportWritten{};
};

}  // namespace cf::gpu
