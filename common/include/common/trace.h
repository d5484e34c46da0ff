// Trace-event recorder: writes Chrome / Perfetto trace-event JSON ("traceEvents").
//
// Thread-safe: any thread may record at any time. When the recorder is disabled each call costs
// one relaxed atomic load and returns. When enabled, events go to one of kShards lock-guarded
// buffers chosen by the recording thread, so SPU workers rarely contend.
//
// Tracks: every event sits on a (pid, tid) track. Host threads use pid kHostPid and a small
// per-thread id (hostThreadId()); simulated clocks (the RSX's GPU time, for instance) use their
// own pid so their timeline is shown apart from host time. Timestamps are nanoseconds; host
// events use nowNs(), simulated ones the simulated clock.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <initializer_list>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "common/error.h"

namespace cf {

// An integer argument shown with an event. `key` must have static storage duration (a literal).
struct TraceArg {
    const char* key;
    int64_t value;
};

struct TraceTrack {
    uint32_t pid;
    uint32_t tid;
};

// A small id for the calling host thread, stable for the thread's life, unique in the process.
uint32_t hostThreadId();

class TraceRecorder {
public:
    static constexpr uint32_t kHostPid = 1;
    static constexpr size_t kMaxArgs = 4;

    TraceRecorder();
    TraceRecorder(const TraceRecorder&) = delete;
    TraceRecorder& operator=(const TraceRecorder&) = delete;

    void setEnabled(bool on) { m_enabled.store(on, std::memory_order_relaxed); }
    bool enabled() const { return m_enabled.load(std::memory_order_relaxed); }

    // Host time since the recorder was created.
    uint64_t nowNs() const;

    // The calling thread's track on the host process.
    static TraceTrack currentThread() { return {kHostPid, hostThreadId()}; }

    // Names shown by the viewer. Cheap enough to call once per thread; recorded even when
    // disabled so a later enable still shows names.
    void nameProcess(uint32_t pid, std::string name);
    void nameThread(TraceTrack track, std::string name);
    void nameCurrentThread(std::string name) { nameThread(currentThread(), std::move(name)); }

    // A span [startNs, startNs + durationNs) on `track`.
    void complete(std::string_view name, std::string_view category, uint64_t startNs, uint64_t durationNs,
                  std::initializer_list<TraceArg> args = {}, TraceTrack track = currentThread());
    // A point in time.
    void instant(std::string_view name, std::string_view category, uint64_t tsNs,
                 std::initializer_list<TraceArg> args = {}, TraceTrack track = currentThread());
    // A counter sample (shown as a graph).
    void counter(std::string_view name, uint64_t tsNs, double value, uint32_t pid = kHostPid);

    size_t eventCount() const;
    void clear();

    std::string toJson() const;
    Status writeJson(const std::string& path) const;

private:
    enum class Phase : char { kComplete = 'X', kInstant = 'i', kCounter = 'C' };
    struct Event {
        std::string name;
        std::string category;
        uint64_t tsNs = 0;
        uint64_t durNs = 0;
        double value = 0;
        TraceTrack track{};
        Phase phase = Phase::kComplete;
        uint8_t argCount = 0;
        std::array<TraceArg, kMaxArgs> args{};
    };
    struct alignas(64) Shard {
        mutable std::mutex mutex;
        std::vector<Event> events;
    };
    static constexpr size_t kShards = 16;

    void record(Event&& e, std::initializer_list<TraceArg> args);

    std::atomic<bool> m_enabled{false};
    std::chrono::steady_clock::time_point m_origin;
    std::array<Shard, kShards> m_shards;
    mutable std::mutex m_namesMutex;
    std::map<uint32_t, std::string> m_processNames;
    std::map<std::pair<uint32_t, uint32_t>, std::string> m_threadNames;
};

// Records a complete event for the enclosing scope on the calling thread.
class TraceScope {
public:
    TraceScope(TraceRecorder* rec, std::string_view name, std::string_view category)
        : m_rec(rec && rec->enabled() ? rec : nullptr), m_name(name), m_category(category),
          m_start(m_rec ? m_rec->nowNs() : 0) {}
    ~TraceScope() {
        if (m_rec) m_rec->complete(m_name, m_category, m_start, m_rec->nowNs() - m_start);
    }
    TraceScope(const TraceScope&) = delete;
    TraceScope& operator=(const TraceScope&) = delete;

private:
    TraceRecorder* m_rec;
    std::string_view m_name;
    std::string_view m_category;
    uint64_t m_start;
};

}  // namespace cf
