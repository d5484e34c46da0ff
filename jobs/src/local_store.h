// Strict mode's local-store layout: where each DMA element and area of a job lands in the 256 KB.
#pragma once

#include <cstdint>
#include <vector>

#include "job_record.h"

namespace cf::jobs::detail {

struct LocalStoreLayout {
    uint32_t inputBase = 0;
    uint32_t inputBytes = 0;
    uint32_t outputBase = 0;
    uint32_t outputBytes = 0;
    uint32_t scratchBase = 0;
    uint32_t scratchBytes = 0;
    uint32_t total = 0;  // every area including code and stack
};

// Places the job's input and output elements (16-byte aligned slots; an element smaller than 16
// bytes sits at the slot offset that matches its address's low 4 bits, as the MFC requires) and
// its areas [code | input | output | scratch | stack]. Checks every MFC rule and the 256 KB
// budget; throws DmaError. Fills the offset vectors (local-store offset of each element).
LocalStoreLayout layoutLocalStore(const JobRecord& job, std::vector<uint32_t>& inputOffsets,
                                  std::vector<uint32_t>& outputOffsets);

}  // namespace cf::jobs::detail
