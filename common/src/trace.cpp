#include "common/trace.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

namespace cf {

uint32_t hostThreadId() {
    static std::atomic<uint32_t> next{1};
    thread_local const uint32_t id = next.fetch_add(1, std::memory_order_relaxed);
    return id;
}

TraceRecorder::TraceRecorder() : m_origin(std::chrono::steady_clock::now()) {}

uint64_t TraceRecorder::nowNs() const {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - m_origin).count());
}

void TraceRecorder::nameProcess(uint32_t pid, std::string name) {
    std::lock_guard lock(m_namesMutex);
    m_processNames[pid] = std::move(name);
}

void TraceRecorder::nameThread(TraceTrack track, std::string name) {
    std::lock_guard lock(m_namesMutex);
    m_threadNames[{track.pid, track.tid}] = std::move(name);
}

void TraceRecorder::record(Event&& e, std::initializer_list<TraceArg> args) {
    CHECK_LE(args.size(), kMaxArgs);
    for (const TraceArg& a : args) e.args[e.argCount++] = a;
    Shard& shard = m_shards[hostThreadId() % kShards];
    std::lock_guard lock(shard.mutex);
    shard.events.push_back(std::move(e));
}

void TraceRecorder::complete(std::string_view name, std::string_view category, uint64_t startNs,
                             uint64_t durationNs, std::initializer_list<TraceArg> args, TraceTrack track) {
    if (!enabled()) return;
    Event e;
    e.name = name;
    e.category = category;
    e.tsNs = startNs;
    e.durNs = durationNs;
    e.track = track;
    e.phase = Phase::kComplete;
    record(std::move(e), args);
}

void TraceRecorder::instant(std::string_view name, std::string_view category, uint64_t tsNs,
                            std::initializer_list<TraceArg> args, TraceTrack track) {
    if (!enabled()) return;
    Event e;
    e.name = name;
    e.category = category;
    e.tsNs = tsNs;
    e.track = track;
    e.phase = Phase::kInstant;
    record(std::move(e), args);
}

void TraceRecorder::counter(std::string_view name, uint64_t tsNs, double value, uint32_t pid) {
    if (!enabled()) return;
    Event e;
    e.name = name;
    e.tsNs = tsNs;
    e.value = value;
    e.track = {pid, 0};
    e.phase = Phase::kCounter;
    record(std::move(e), {});
}

size_t TraceRecorder::eventCount() const {
    size_t n = 0;
    for (const Shard& s : m_shards) {
        std::lock_guard lock(s.mutex);
        n += s.events.size();
    }
    return n;
}

void TraceRecorder::clear() {
    for (Shard& s : m_shards) {
        std::lock_guard lock(s.mutex);
        s.events.clear();
    }
}

std::string TraceRecorder::toJson() const {
    using nlohmann::json;
    std::vector<Event> all;
    for (const Shard& s : m_shards) {
        std::lock_guard lock(s.mutex);
        all.insert(all.end(), s.events.begin(), s.events.end());
    }
    // Sorted by time so the file reads in order and diffs stay small.
    std::stable_sort(all.begin(), all.end(), [](const Event& a, const Event& b) { return a.tsNs < b.tsNs; });

    json events = json::array();
    {
        std::lock_guard lock(m_namesMutex);
        for (const auto& [pid, name] : m_processNames)
            events.push_back({{"ph", "M"}, {"name", "process_name"}, {"pid", pid}, {"tid", 0}, {"args", {{"name", name}}}});
        for (const auto& [track, name] : m_threadNames)
            events.push_back({{"ph", "M"}, {"name", "thread_name"}, {"pid", track.first}, {"tid", track.second},
                              {"args", {{"name", name}}}});
    }
    for (const Event& e : all) {
        json j = {{"name", e.name}, {"ph", std::string(1, static_cast<char>(e.phase))},
                  {"ts", static_cast<double>(e.tsNs) / 1000.0}, {"pid", e.track.pid}, {"tid", e.track.tid}};
        if (!e.category.empty()) j["cat"] = e.category;
        if (e.phase == Phase::kComplete) j["dur"] = static_cast<double>(e.durNs) / 1000.0;
        if (e.phase == Phase::kInstant) j["s"] = "t";
        if (e.phase == Phase::kCounter) {
            j["args"] = {{"value", e.value}};
        } else if (e.argCount > 0) {
            json args = json::object();
            for (uint8_t i = 0; i < e.argCount; ++i) args[e.args[i].key] = e.args[i].value;
            j["args"] = std::move(args);
        }
        events.push_back(std::move(j));
    }
    return json{{"traceEvents", std::move(events)}, {"displayTimeUnit", "ns"}}.dump();
}

Status TraceRecorder::writeJson(const std::string& path) const {
    // Write beside the target and rename, so an existing trace is never left half-written.
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) return Error{"cannot write trace", path, std::strerror(errno)};
        out << toJson() << '\n';
        if (!out.flush()) return Error{"cannot write trace", path, std::strerror(errno)};
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        std::remove(tmp.c_str());
        return Error{"cannot write trace", path, why};
    }
    return {};
}

}  // namespace cf
