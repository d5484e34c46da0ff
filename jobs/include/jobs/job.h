// A job: a small descriptor in the manner of a SPURS job descriptor (CellSpursJob256), and the
// context its entry point runs with.
//
// The descriptor names an entry point, a DMA input list (main-memory ranges to bring in), an
// output list (ranges to write back) and the local-store sizes the job needs. The same
// descriptor runs in either mode:
//   strict  the job owns its SPU's 256 KB local store: inputs are copied in (DMA get), the entry
//           point works on local-store copies, outputs are copied back (DMA put) after it
//           returns; every transfer obeys the MFC rules (dma.h) and the sizes must fit in 256 KB.
//   direct  input(i) / output(i) are the main-memory ranges themselves; nothing is copied or
//           checked. For code that does not need the emulation.
// A job that reads only input(i), writes only output(i) and uses scratch() for the rest behaves
// the same in both modes. In strict mode output buffers start with unspecified contents, and a
// job that fails (throws, or breaks a DMA rule) writes nothing back.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/check.h"
#include "jobs/dma.h"

namespace cf::jobs {

class JobContext;
class SpuPool;

enum class ExecMode : uint8_t {
    kPoolDefault,  // the pool's PoolOptions::defaultMode
    kStrict,
    kDirect,
};

// Scheduling priority, used by Strategy::kPriority (other strategies ignore it).
enum class Priority : uint8_t { kHigh = 0, kNormal = 1, kLow = 2 };
inline constexpr int kPriorityLevels = 3;

// Local-store sizes, as in a SPURS job descriptor (sizeBinary, sizeInOrInOut, sizeOut,
// sizeScratch, sizeStack). Zero input/output means "exactly what the list needs". Strict mode
// lays the local store out as [code | input buffer | output buffer | scratch | stack], each area
// 16-byte aligned, and fails the job when the total exceeds kLocalStoreBytes.
struct LocalStoreSizes {
    uint32_t code = 0;     // bytes of the job's binary (reserved; native entry points use none)
    uint32_t input = 0;    // input buffer; 0 = the input list's packed size
    uint32_t output = 0;   // output buffer; 0 = the output list's packed size
    uint32_t scratch = 0;  // JobContext::scratch()
    uint32_t stack = 0;    // reserved for the job's stack
};

// The entry point: a callable taking JobContext& (or nothing), stored inline without heap
// allocation. Its captures must fit in kInlineBytes and be copyable; keep larger state in memory
// the job reads and capture a pointer to it.
class JobEntry {
public:
    static constexpr size_t kInlineBytes = 32;

    JobEntry() = default;

    template <typename F>
        requires(!std::is_same_v<std::decay_t<F>, JobEntry> &&
                 (std::is_invocable_v<std::decay_t<F>&, JobContext&> || std::is_invocable_v<std::decay_t<F>&>))
    JobEntry(F&& f) {  // NOLINT: implicit, so a lambda can be passed where a JobEntry is expected
        using Fn = std::decay_t<F>;
        static_assert(sizeof(Fn) <= kInlineBytes,
                      "a job entry's captures must fit in JobEntry::kInlineBytes (32 bytes): capture a pointer "
                      "to larger state instead");
        static_assert(alignof(Fn) <= alignof(std::max_align_t) && alignof(Fn) <= 8,
                      "a job entry's captures must not need more than 8-byte alignment");
        static_assert(std::is_copy_constructible_v<Fn>, "a job entry must be copyable (job chains re-run it)");
        static_assert(std::is_nothrow_move_constructible_v<Fn>, "a job entry must be nothrow-movable");
        ::new (static_cast<void*>(m_buf)) Fn(std::forward<F>(f));
        m_ops = &kOps<Fn>;
    }

    JobEntry(const JobEntry& o) : m_ops(o.m_ops) {
        if (m_ops == nullptr) return;
        if (m_ops->trivial)
            std::memcpy(m_buf, o.m_buf, kInlineBytes);
        else
            m_ops->copy(m_buf, o.m_buf);
    }
    JobEntry(JobEntry&& o) noexcept : m_ops(o.m_ops) {
        if (m_ops) {
            moveFrom(o);
            o.m_ops = nullptr;
        }
    }
    JobEntry& operator=(const JobEntry& o) {
        if (this != &o) {
            JobEntry tmp(o);
            *this = std::move(tmp);
        }
        return *this;
    }
    JobEntry& operator=(JobEntry&& o) noexcept {
        if (this != &o) {
            reset();
            m_ops = o.m_ops;
            if (m_ops) {
                moveFrom(o);
                o.m_ops = nullptr;
            }
        }
        return *this;
    }
    ~JobEntry() { reset(); }

    explicit operator bool() const { return m_ops != nullptr; }
    void operator()(JobContext& ctx) { m_ops->invoke(m_buf, ctx); }

    void reset() noexcept {
        if (m_ops) {
            if (!m_ops->trivial) m_ops->destroy(m_buf);
            m_ops = nullptr;
        }
    }

private:
    struct Ops {
        void (*invoke)(void* self, JobContext& ctx);
        void (*copy)(void* dst, const void* src);
        void (*move)(void* dst, void* src) noexcept;  // move-constructs dst from src, src stays to be destroyed
        void (*destroy)(void* self) noexcept;
        bool trivial;  // trivially copyable and destructible: moved by copying bytes, nothing to destroy
    };
    // Takes o's callable (m_ops already set); o is left to be forgotten, not destroyed.
    void moveFrom(JobEntry& o) noexcept {
        if (m_ops->trivial) {
            std::memcpy(m_buf, o.m_buf, kInlineBytes);
        } else {
            m_ops->move(m_buf, o.m_buf);
            m_ops->destroy(o.m_buf);
        }
    }
    template <typename Fn>
    static void invokeImpl(void* self, JobContext& ctx) {
        Fn& f = *std::launder(static_cast<Fn*>(self));
        if constexpr (std::is_invocable_v<Fn&, JobContext&>)
            f(ctx);
        else
            f();
    }
    template <typename Fn>
    static constexpr Ops kOps = {
        &invokeImpl<Fn>,
        [](void* dst, const void* src) { ::new (dst) Fn(*std::launder(static_cast<const Fn*>(src))); },
        [](void* dst, void* src) noexcept {
            if constexpr (std::is_trivially_copyable_v<Fn>)
                std::memcpy(dst, src, sizeof(Fn));
            else
                ::new (dst) Fn(std::move(*std::launder(static_cast<Fn*>(src))));
        },
        [](void* self) noexcept {
            if constexpr (!std::is_trivially_destructible_v<Fn>) std::launder(static_cast<Fn*>(self))->~Fn();
        },
        std::is_trivially_copyable_v<Fn> && std::is_trivially_destructible_v<Fn>,
    };

    const Ops* m_ops = nullptr;
    alignas(8) unsigned char m_buf[kInlineBytes];
};
static_assert(sizeof(JobEntry) == 40, "JobEntry is kept to 40 bytes so a job's hot fields share one cache line");

// A job descriptor. An aggregate, so it reads well with designated initializers:
//   pool.submit({.name = "cull", .entry = [&](JobContext& c) { ... }, .inputs = {{ptr, 4096}}});
// (Every member has a default initializer so that any of them may be left out.)
struct JobDesc {
    std::string name{};                // shown in traces and error messages; empty = "job"
    JobEntry entry{};                  // required
    std::vector<DmaInput> inputs{};    // DMA input list: element i is JobContext::input(i)
    std::vector<DmaOutput> outputs{};  // output list: element i is JobContext::output(i)
    LocalStoreSizes localStore{};
    ExecMode mode = ExecMode::kPoolDefault;
    Priority priority = Priority::kNormal;
};

// What a job's entry point sees. Valid only inside the entry point, on the SPU running it.
class JobContext {
public:
    // The SPU (0-based) running this job, and the mode it runs in (kStrict or kDirect).
    int spu() const { return m_spu; }
    ExecMode mode() const { return m_mode; }
    std::string_view name() const { return m_name; }
    SpuPool& pool() const { return *m_pool; }

    size_t inputCount() const { return m_inputs->size(); }
    size_t outputCount() const { return m_outputs->size(); }
    // Element i of the input list: its local-store copy (strict) or main memory (direct).
    std::span<const std::byte> input(size_t i) const;
    // Element i of the output list: its local-store buffer (strict) or main memory (direct).
    std::span<std::byte> output(size_t i) const;
    // Typed views; CHECK that the element's size and address suit T.
    template <typename T>
    std::span<const T> inputAs(size_t i) const {
        return reinterpretSpan<const T>(input(i));
    }
    template <typename T>
    std::span<T> outputAs(size_t i) const {
        return reinterpretSpan<T>(output(i));
    }
    // LocalStoreSizes::scratch bytes: in local store (strict) or in a per-SPU main-memory buffer
    // (direct). Contents are unspecified at entry.
    std::span<std::byte> scratch() const { return m_scratch; }
    // The whole local store of this SPU (strict); empty in direct mode.
    std::span<std::byte> localStore() const { return m_localStore; }

    // Explicit transfers while the job runs (mfc_get / mfc_put), e.g. to stream data through
    // scratch. Strict mode checks the MFC rules (`local` must lie in localStore()) and throws
    // DmaError; direct mode copies. Both count the bytes towards the job's DMA total.
    void dmaGet(void* local, const void* ea, uint32_t size);
    void dmaPut(void* ea, const void* local, uint32_t size);

    // Bytes moved by DMA for this job so far (inputs, explicit transfers; outputs after return).
    uint64_t dmaBytes() const { return m_dmaGetBytes + m_dmaPutBytes; }

private:
    friend class SpuPool;
    JobContext() = default;

    template <typename T>
    static std::span<T> reinterpretSpan(std::span<std::conditional_t<std::is_const_v<T>, const std::byte, std::byte>> s) {
        CHECK_MSG(s.size() % sizeof(T) == 0, "element of " << s.size() << " bytes is not a whole number of "
                                                           << sizeof(T) << "-byte values");
        CHECK_MSG(reinterpret_cast<uintptr_t>(s.data()) % alignof(T) == 0, "element is not aligned for the type");
        return {reinterpret_cast<T*>(s.data()), s.size() / sizeof(T)};
    }

    int m_spu = 0;
    ExecMode m_mode = ExecMode::kDirect;
    std::string_view m_name;
    SpuPool* m_pool = nullptr;
    const std::vector<DmaInput>* m_inputs = nullptr;
    const std::vector<DmaOutput>* m_outputs = nullptr;
    const uint32_t* m_inputOffsets = nullptr;   // strict: local-store offset of each input element
    const uint32_t* m_outputOffsets = nullptr;  // strict: local-store offset of each output element
    std::span<std::byte> m_scratch;
    std::span<std::byte> m_localStore;
    uint64_t m_dmaGetBytes = 0;
    uint64_t m_dmaPutBytes = 0;
    uint64_t m_dmaTransfers = 0;
};

// The error a job's waiters see when the pool cancelled it at shutdown (ShutdownMode::kCancel).
class JobCancelled : public std::runtime_error {
public:
    explicit JobCancelled(const std::string& jobName);
};

}  // namespace cf::jobs
