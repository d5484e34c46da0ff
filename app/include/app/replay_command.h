// `cellframe replay --raw FILE`: execute a file of raw RSX words on a fresh RSX.
//
// The words are placed at IO offset 0 of a mapped main-memory region (the file's size rounded up
// to 1 MiB), so JUMP and CALL targets are byte offsets into the file; get = 0, put = the file's
// size (whole words). Local memory and labels start zeroed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "gpu_emu/rsx.h"

namespace cf::app {

struct ReplayOptions {
    std::string path;
    bool raw = false;
    uint32_t watchdogMs = 2000;
};

struct ReplayReport {
    nlohmann::json json;               // "fault", "labels", "reports", "words_read", "draws", …
    std::optional<cf::gpu::Fault> fault;
};

// Bad input (unreadable, empty file; not --raw) is an Error; a stream that faults is a report
// with `fault` set.
cf::Result<ReplayReport> replayRaw(const ReplayOptions& options);

// The short human-readable summary of a report.
std::string formatReplayTable(const ReplayReport& report);

}  // namespace cf::app
