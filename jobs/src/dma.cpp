#include "jobs/dma.h"

#include <cstdio>

namespace cf::jobs {
namespace {

std::string hex(uint64_t v) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "0x%llx", static_cast<unsigned long long>(v));
    return buf;
}

}  // namespace

std::string_view dmaRuleName(DmaRule rule) {
    switch (rule) {
        case DmaRule::kSize: return "size";
        case DmaRule::kAlignment: return "alignment";
        case DmaRule::kTransferSize: return "transfer-size";
        case DmaRule::kListLength: return "list-length";
        case DmaRule::kLocalStoreBudget: return "local-store-budget";
        case DmaRule::kBufferSize: return "buffer-size";
        case DmaRule::kLocalStoreRange: return "local-store-range";
        case DmaRule::kAddress: return "address";
    }
    return "unknown";
}

DmaError::DmaError(DmaRule rule, const std::string& detail)
    : std::runtime_error("DMA rule '" + std::string(dmaRuleName(rule)) + "' violated: " + detail), m_rule(rule) {}

bool dmaTransferValid(const void* ea, uint64_t lsAddress, uint64_t size) {
    if (size == 0) return true;
    const auto eaValue = reinterpret_cast<uintptr_t>(ea);
    if (ea == nullptr || size > kDmaMaxTransferBytes) return false;
    if (size == 1 || size == 2 || size == 4 || size == 8)
        return eaValue % size == 0 && (eaValue & 15) == (lsAddress & 15);
    return size % kDmaAlignment == 0 && eaValue % kDmaAlignment == 0 && lsAddress % kDmaAlignment == 0;
}

void checkDmaTransfer(const void* ea, uint64_t lsAddress, uint64_t size, std::string_view what) {
    if (size == 0) return;  // the MFC accepts and ignores an empty transfer
    const std::string who(what);
    const auto eaValue = reinterpret_cast<uintptr_t>(ea);
    if (ea == nullptr) throw DmaError(DmaRule::kAddress, who + " has a null effective address");
    if (size > kDmaMaxTransferBytes)
        throw DmaError(DmaRule::kTransferSize, who + " moves " + std::to_string(size) +
                                                   " bytes; one MFC transfer moves at most 16384 (16 KB)");
    const bool small = size == 1 || size == 2 || size == 4 || size == 8;
    if (!small && size % kDmaAlignment != 0)
        throw DmaError(DmaRule::kSize, who + " moves " + std::to_string(size) +
                                           " bytes; a transfer is 1, 2, 4, 8 or a multiple of 16 bytes");
    if (!small) {
        if (eaValue % kDmaAlignment != 0)
            throw DmaError(DmaRule::kAlignment,
                           who + ": effective address " + hex(eaValue) + " is not 16-byte aligned");
        if (lsAddress % kDmaAlignment != 0)
            throw DmaError(DmaRule::kAlignment,
                           who + ": local-store address " + hex(lsAddress) + " is not 16-byte aligned");
    } else {
        if (eaValue % size != 0)
            throw DmaError(DmaRule::kAlignment, who + ": effective address " + hex(eaValue) +
                                                    " is not aligned to its " + std::to_string(size) + "-byte size");
        if ((eaValue & 15) != (lsAddress & 15))
            throw DmaError(DmaRule::kAlignment, who + ": local-store address " + hex(lsAddress) +
                                                    " and effective address " + hex(eaValue) +
                                                    " differ in their low 4 bits");
    }
}

}  // namespace cf::jobs
