#include "app/replay_command.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>

#include "app/file_io.h"

namespace cf::app {

namespace gpu = cf::gpu;

cf::Result<ReplayReport> replayRaw(const ReplayOptions& options) {
    if (!options.raw) {
        return Error{"capture files are not supported yet", options.path,
                     "pass --raw to execute a file of little-endian 32-bit RSX words", ExitCode::kUsage};
    }
    if (options.watchdogMs == 0) return Error{"invalid option", "--watchdog-ms", "must be at least 1", ExitCode::kUsage};
    auto file = readRawWords(options.path);
    if (!file) return file.error();
    const std::vector<uint32_t>& words = file->words;
    const size_t bytes = words.size() * 4;
    if (bytes > gpu::kIoSpaceSize / 2)
        return Error{"stream too large", options.path, "more than 256 MiB of words does not fit the IO space"};

    gpu::RsxConfig cfg;
    cfg.watchdog = std::chrono::milliseconds(options.watchdogMs);
    gpu::Rsx rsx(cfg);
    const size_t mapped = (bytes + gpu::kIoPageSize - 1) / gpu::kIoPageSize * gpu::kIoPageSize;
    std::unique_ptr<uint32_t, decltype(&std::free)> main(static_cast<uint32_t*>(std::aligned_alloc(4096, mapped)), &std::free);
    CHECK(main);
    std::memset(main.get(), 0, mapped);
    std::copy(words.begin(), words.end(), main.get());
    if (cf::Status s = rsx.memory().mapMainMemory(0, main.get(), mapped); !s) return s.error();

    rsx.setGetPut(0, static_cast<uint32_t>(bytes));
    // The watchdog ends every wait that cannot finish; a loop that keeps executing commands never
    // waits, so the host also gives up after a time that grows with the stream.
    const auto limit = std::chrono::milliseconds(std::max<uint64_t>(2000, 4ull * options.watchdogMs) + words.size() / 65536);
    if (rsx.waitIdle(limit) == gpu::WaitResult::kTimeout) {
        rsx.raiseHang("the stream did not reach its end within " + std::to_string(limit.count()) +
                      " ms (a JUMP loop that executes commands?)");
        rsx.waitIdle(std::chrono::milliseconds(10000));
    }

    ReplayReport report;
    report.fault = rsx.fault();
    nlohmann::json& j = report.json;
    if (report.fault) {
        j["fault"] = {{"kind", gpu::faultKindName(report.fault->kind)},
                      {"get", report.fault->get},
                      {"word", report.fault->word},
                      {"message", report.fault->message}};
    } else {
        j["fault"] = nullptr;
    }
    nlohmann::json labels = nlohmann::json::object();
    const auto written = rsx.memory().labelsWritten();
    for (uint32_t i = 0; i < gpu::kLabelCount; ++i)
        if (written[i]) labels[std::to_string(i)] = rsx.memory().readLabel(i);
    j["labels"] = std::move(labels);
    nlohmann::json reports = nlohmann::json::array();
    const auto reportsWritten = rsx.memory().reportsWritten();
    for (uint32_t i = 0; i < gpu::kReportCount; ++i) {
        if (!reportsWritten[i]) continue;
        const gpu::ReportEntry e = rsx.memory().readReport(i * gpu::kReportStride);
        reports.push_back({{"offset", i * gpu::kReportStride}, {"timestamp", e.timestamp}, {"value", e.value}});
    }
    j["reports"] = std::move(reports);
    const gpu::RsxCounters k = rsx.counters();
    j["words_read"] = k.wordsRead;
    j["draws"] = k.draws;
    j["draws_skipped"] = k.drawsSkipped;
    j["clears"] = k.clears;
    j["clears_skipped"] = k.clearsSkipped;
    j["get"] = rsx.get();
    j["put"] = rsx.put();
    j["ref"] = rsx.ref();
    j["gpu_time_ns"] = rsx.gpuTimeNs();
    j["starvation_ns"] = k.starvationNs;
    j["acquire_stall_ns"] = k.acquireStallNs;
    return report;
}

std::string formatReplayTable(const ReplayReport& r) {
    const nlohmann::json& j = r.json;
    std::ostringstream s;
    s << "outcome        " << (r.fault ? std::string("fault: ") + gpu::faultKindName(r.fault->kind) : "ran to the end") << '\n'
      << "words read     " << j["words_read"] << '\n'
      << "draws          " << j["draws"] << " (" << j["draws_skipped"] << " skipped by conditional rendering)\n"
      << "clears         " << j["clears"] << " (" << j["clears_skipped"] << " skipped)\n"
      << "labels written " << j["labels"].size() << '\n'
      << "reports        " << j["reports"].size() << '\n'
      << "gpu time       " << j["gpu_time_ns"].get<uint64_t>() / 1000.0 << " us (timing model)\n";
    for (const auto& [index, value] : j["labels"].items()) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "  label %3s = 0x%08x\n", index.c_str(), value.get<uint32_t>());
        s << buf;
    }
    return s.str();
}

}  // namespace cf::app
