// A FIFO in 1 MiB of mapped main memory at IO offset 0, with a CommandWriter over it.
#pragma once

#include <cstdlib>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "cmdbuf/writer.h"
#include "gpu_emu/rsx.h"

namespace cf::gpu::test {

inline RsxConfig smallConfig(RsxConfig c = {}) {
    c.localMemoryBytes = size_t{16} << 20;
    return c;
}

struct Fifo {
    static constexpr size_t kBytes = kIoPageSize;

    explicit Fifo(RsxConfig cfg = smallConfig())
        : rsx(cfg), main(static_cast<uint32_t*>(std::aligned_alloc(4096, kBytes)), &std::free),
          w(std::span<uint32_t>(main.get(), kBytes / 4), 0) {
        std::fill_n(main.get(), kBytes / 4, 0u);
        EXPECT_TRUE(rsx.memory().mapMainMemory(0, main.get(), kBytes).ok());
    }

    // A writer for a sub-list at `ioOffset` (inside the mapped MiB).
    cmdbuf::CommandWriter sub(uint32_t ioOffset, size_t words = 1024) {
        return cmdbuf::CommandWriter(std::span<uint32_t>(main.get() + ioOffset / 4, words), ioOffset);
    }
    uint32_t& word(uint32_t ioOffset) { return main.get()[ioOffset / 4]; }

    void kick() { rsx.setPut(w.offset()); }
    WaitResult finish(int ms = 5000) { return rsx.waitIdle(std::chrono::milliseconds(ms)); }
    void run() {
        kick();
        ASSERT_EQ(finish(), WaitResult::kIdle) << (rsx.fault() ? rsx.fault()->message : "timeout");
    }

    Rsx rsx;
    std::unique_ptr<uint32_t, decltype(&std::free)> main;
    cmdbuf::CommandWriter w;
};

// Polls `cond` until true or ~5 s pass (a test-side wait on an observable state, not a sleep).
template <typename F>
bool eventually(F cond) {
    for (int i = 0; i < 500000; ++i) {
        if (cond()) return true;
        if (i > 1000) std::this_thread::sleep_for(std::chrono::microseconds(10));
        else std::this_thread::yield();
    }
    return cond();
}

// A gate a test's sampleCounter hook blocks on, to hold a draw "in flight" in the back end.
struct Gate {
    std::atomic<int> entered{0};
    std::atomic<bool> open{false};
    void wait() {
        entered.fetch_add(1);
        while (!open.load()) std::this_thread::yield();
    }
};

}  // namespace cf::gpu::test

namespace cf::gpu::test {

namespace a = cmdbuf::args;
namespace gcm = cmdbuf::gcm;

// Vertex attribute 0: float3 positions at local offset 0 (zeroed memory is fine: nothing rasterizes yet).
inline bool emitVertexArray(cmdbuf::CommandWriter& w) {
    return w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = gcm::VertexType::F, .size = 3, .stride = 12}, 0) &&
           w.put(a::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = 0, .location = gcm::Location::LOCAL}, 0);
}

inline bool emitDraw(cmdbuf::CommandWriter& w, uint32_t vertices = 3, uint32_t primitive = gcm::Primitive::TRIANGLES) {
    return w.put(a::NV4097_SET_BEGIN_END{.primitive = primitive}) &&
           w.put(a::NV4097_DRAW_ARRAYS{.first = 0, .count = vertices}) &&
           w.put(a::NV4097_SET_BEGIN_END{.primitive = gcm::Primitive::END});
}

inline bool emitCommandLabel(cmdbuf::CommandWriter& w, uint32_t label, uint32_t value) {
    return w.put(a::NV406E_SEMAPHORE_OFFSET{.offset = label * kLabelStride}) &&
           w.put(a::NV406E_SEMAPHORE_RELEASE{.value = value});
}

inline bool emitBackEndLabel(cmdbuf::CommandWriter& w, uint32_t label, uint32_t value) {
    return w.put(a::NV4097_SET_SEMAPHORE_OFFSET{.offset = label * kLabelStride}) &&
           w.put(a::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = backEndSemaphoreValue(value)});
}

}  // namespace cf::gpu::test
