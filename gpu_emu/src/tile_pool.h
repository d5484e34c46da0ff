// The RSX's tile threads (llvmpipe's rast threads): a pool that runs a draw's tasks — vertex
// chunks, setup chunks, tiles — in parallel. Private to gpu_emu/src.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace cf::gpu {

// A pool of host threads that rasterizes tiles: the RSX's own parallelism, separate from the SPU
// workers. run() blocks until every task ran; the calling thread takes part.
class TilePool {
public:
    explicit TilePool(uint32_t threads, const std::string& name);
    ~TilePool();
    TilePool(const TilePool&) = delete;
    TilePool& operator=(const TilePool&) = delete;

    uint32_t threads() const { return static_cast<uint32_t>(m_workers.size()) + 1; }
    // fn(task, worker): worker is 0 for the caller, 1.. for pool threads.
    void run(uint32_t tasks, const std::function<void(uint32_t, uint32_t)>& fn);

private:
    void workerLoop(uint32_t worker);

    std::vector<std::thread> m_workers;
    std::mutex m_mutex;
    std::condition_variable m_start, m_done;
    const std::function<void(uint32_t, uint32_t)>* m_fn = nullptr;
    uint32_t m_tasks = 0;
    std::atomic<uint32_t> m_next{0};
    uint32_t m_running = 0;
    uint64_t m_generation = 0;
    bool m_stop = false;
};

}  // namespace cf::gpu
