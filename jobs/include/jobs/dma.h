// DMA between main memory and an SPU's local store, with the MFC's rules.
//
// In strict mode every transfer a job makes — the descriptor's input and output lists and the
// explicit JobContext::dmaGet / dmaPut calls — is checked against the rules the Cell's Memory
// Flow Controller enforces (Cell Broadband Engine Programming Handbook, "DMA transfers"). A
// violation fails the job with a DmaError naming the rule; nothing is copied. Direct mode
// checks nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace cf::jobs {

// Local store of one SPU: 256 KB for code, data and stack.
inline constexpr uint32_t kLocalStoreBytes = 256 * 1024;
// One MFC transfer moves at most 16 KB.
inline constexpr uint32_t kDmaMaxTransferBytes = 16 * 1024;
// A DMA list holds at most 2048 elements.
inline constexpr uint32_t kDmaMaxListElements = 2048;
// Transfers of 16 bytes or more move whole quadwords from quadword-aligned addresses.
inline constexpr uint32_t kDmaAlignment = 16;

// A main-memory range a job reads: brought into local store before the job starts ("DMA get").
struct DmaInput {
    const void* ea = nullptr;  // effective (main-memory) address
    uint32_t size = 0;
};

// A main-memory range a job writes: copied back from local store after it returns ("DMA put").
struct DmaOutput {
    void* ea = nullptr;
    uint32_t size = 0;
};

// The rules of an MFC transfer. Each violation names one.
enum class DmaRule : uint8_t {
    kSize,             // size must be 1, 2, 4, 8 or a multiple of 16 bytes
    kAlignment,        // >= 16 bytes: 16-byte aligned; smaller: naturally aligned; LS and EA agree in bits 3:0
    kTransferSize,     // at most 16 KB per transfer
    kListLength,       // at most 2048 elements per DMA list
    kLocalStoreBudget, // code + buffers + scratch + stack fit in 256 KB
    kBufferSize,       // a declared input/output buffer is smaller than its list needs
    kLocalStoreRange,  // an explicit transfer's local-store side lies outside the local store
    kAddress,          // a null effective address
};

// The rule's stable name, used in messages and tests: "size", "alignment", "transfer-size",
// "list-length", "local-store-budget", "buffer-size", "local-store-range", "address".
std::string_view dmaRuleName(DmaRule rule);

// A strict-mode violation. what() reads "DMA rule '<name>' violated: <detail>".
class DmaError : public std::runtime_error {
public:
    DmaError(DmaRule rule, const std::string& detail);
    DmaRule rule() const { return m_rule; }

private:
    DmaRule m_rule;
};

// True when a transfer of `size` bytes between `ea` and local-store offset `lsAddress` obeys
// every per-transfer rule. Cheap; checkDmaTransfer says why not.
bool dmaTransferValid(const void* ea, uint64_t lsAddress, uint64_t size);

// Checks one transfer of `size` bytes between effective address `ea` and local-store address
// `lsAddress` (an offset in the local store). Throws DmaError; `what` names the transfer in the
// message ("input element 3").
void checkDmaTransfer(const void* ea, uint64_t lsAddress, uint64_t size, std::string_view what);

}  // namespace cf::jobs
