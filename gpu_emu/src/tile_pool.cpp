#include "tile_pool.h"

#include <pthread.h>

#include <algorithm>

namespace cf::gpu {

TilePool::TilePool(uint32_t threads, const std::string& name) {
    const uint32_t n = std::max<uint32_t>(threads, 1);
    for (uint32_t w = 1; w < n; ++w) {
        m_workers.emplace_back([this, w, name] {
            pthread_setname_np(pthread_self(), (name + " tile" + std::to_string(w)).substr(0, 15).c_str());
            workerLoop(w);
        });
    }
}

TilePool::~TilePool() {
    {
        std::lock_guard lk(m_mutex);
        m_stop = true;
    }
    m_start.notify_all();
    for (auto& t : m_workers) t.join();
}

void TilePool::run(uint32_t tasks, const std::function<void(uint32_t, uint32_t)>& fn) {
    if (tasks == 0) return;
    if (m_workers.empty() || tasks == 1) {
        for (uint32_t t = 0; t < tasks; ++t) fn(t, 0);
        return;
    }
    {
        std::lock_guard lk(m_mutex);
        m_fn = &fn;
        m_tasks = tasks;
        m_next.store(0);
        m_running = static_cast<uint32_t>(m_workers.size());
        ++m_generation;
    }
    m_start.notify_all();
    for (uint32_t t; (t = m_next.fetch_add(1)) < tasks;) fn(t, 0);
    std::unique_lock lk(m_mutex);
    m_done.wait(lk, [&] { return m_running == 0; });
    m_fn = nullptr;
}

void TilePool::workerLoop(uint32_t worker) {
    uint64_t seen = 0;
    while (true) {
        const std::function<void(uint32_t, uint32_t)>* fn;
        uint32_t tasks;
        {
            std::unique_lock lk(m_mutex);
            m_start.wait(lk, [&] { return m_stop || m_generation != seen; });
            if (m_stop) return;
            seen = m_generation;
            fn = m_fn;
            tasks = m_tasks;
        }
        for (uint32_t t; (t = m_next.fetch_add(1)) < tasks;) (*fn)(t, worker);
        std::lock_guard lk(m_mutex);
        if (--m_running == 0) m_done.notify_all();
    }
}

}  // namespace cf::gpu
