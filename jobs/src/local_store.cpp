#include "local_store.h"

#include <string>

#include "jobs/dma.h"

namespace cf::jobs::detail {
namespace {

constexpr uint64_t roundUp16(uint64_t v) { return (v + 15) & ~uint64_t{15}; }

std::string jobLabel(const std::string& name) { return "job '" + (name.empty() ? std::string("job") : name) + "'"; }

// Packs one list into 16-byte slots starting at offset 0 of its buffer; returns the packed size.
template <typename Element>
uint64_t packList(const std::string& name, const std::vector<Element>& list, const char* kind,
                  std::vector<uint32_t>& offsets) {
    if (list.size() > kDmaMaxListElements)
        throw DmaError(DmaRule::kListLength, jobLabel(name) + ": " + kind + " list has " + std::to_string(list.size()) +
                                                 " elements; a DMA list holds at most 2048");
    offsets.resize(list.size());
    uint64_t cursor = 0;
    for (size_t i = 0; i < list.size(); ++i) {
        const Element& e = list[i];
        const uint64_t ea = reinterpret_cast<uintptr_t>(e.ea);
        const uint64_t slot = e.size < 16 ? (ea & 15) : 0;
        const uint64_t at = cursor + slot;
        if (!dmaTransferValid(e.ea, at, e.size))
            checkDmaTransfer(e.ea, at, e.size, jobLabel(name) + ": " + kind + " element " + std::to_string(i));
        offsets[i] = static_cast<uint32_t>(at);  // relative to the buffer; rebased below
        cursor = roundUp16(at + e.size);
    }
    return cursor;
}

}  // namespace

LocalStoreLayout layoutLocalStore(const JobRecord& job, std::vector<uint32_t>& inputOffsets,
                                  std::vector<uint32_t>& outputOffsets) {
    const LocalStoreSizes& s = job.localStore;
    // Buffers start 16-byte aligned, so slot offsets inside them keep their alignment; the
    // element checks see buffer-relative addresses with the same low 4 bits.
    const uint64_t code = roundUp16(s.code);
    const uint64_t inNeed = packList(job.name, job.inputs, "input", inputOffsets);
    const uint64_t outNeed = packList(job.name, job.outputs, "output", outputOffsets);
    if (s.input != 0 && s.input < inNeed)
        throw DmaError(DmaRule::kBufferSize, jobLabel(job.name) + ": input list needs " + std::to_string(inNeed) +
                                                 " bytes of local store; the input buffer is " +
                                                 std::to_string(s.input));
    if (s.output != 0 && s.output < outNeed)
        throw DmaError(DmaRule::kBufferSize, jobLabel(job.name) + ": output list needs " + std::to_string(outNeed) +
                                                 " bytes of local store; the output buffer is " +
                                                 std::to_string(s.output));
    const uint64_t in = roundUp16(s.input != 0 ? s.input : inNeed);
    const uint64_t out = roundUp16(s.output != 0 ? s.output : outNeed);
    const uint64_t scratch = roundUp16(s.scratch);
    const uint64_t stack = roundUp16(s.stack);
    const uint64_t total = code + in + out + scratch + stack;
    if (total > kLocalStoreBytes)
        throw DmaError(DmaRule::kLocalStoreBudget,
                       jobLabel(job.name) + " needs " + std::to_string(total) + " bytes of local store (code " + std::to_string(code) +
                           ", input " + std::to_string(in) + ", output " + std::to_string(out) + ", scratch " +
                           std::to_string(scratch) + ", stack " + std::to_string(stack) + "); an SPU has 262144 (256 KB)");

    LocalStoreLayout l;
    l.inputBase = static_cast<uint32_t>(code);
    l.inputBytes = static_cast<uint32_t>(in);
    l.outputBase = static_cast<uint32_t>(code + in);
    l.outputBytes = static_cast<uint32_t>(out);
    l.scratchBase = static_cast<uint32_t>(code + in + out);
    l.scratchBytes = static_cast<uint32_t>(scratch);
    l.total = static_cast<uint32_t>(total);
    for (uint32_t& o : inputOffsets) o += l.inputBase;
    for (uint32_t& o : outputOffsets) o += l.outputBase;
    return l;
}

}  // namespace cf::jobs::detail
