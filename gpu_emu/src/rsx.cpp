// The RSX object: construction, reset state and the host API (FIFO control, waits, faults). The
// front end, the method-handler table and the back end are in front_end.cpp,
// method_handlers.cpp and back_end.cpp (rsx_impl.h).
#include "gpu_emu/rsx.h"

#include <algorithm>
#include <cstdio>

#include "rsx_impl.h"

namespace cf::gpu {

using cmdbuf::Method;
using detail::regAddr;
namespace g = cmdbuf::gcm;

const char* faultKindName(FaultKind k) {
    switch (k) {
        case FaultKind::kInvalidCommand: return "invalid_command";
        case FaultKind::kUnknownMethod: return "unknown_method";
        case FaultKind::kBadAddress: return "bad_address";
        case FaultKind::kBadJumpTarget: return "bad_jump_target";
        case FaultKind::kNestedCall: return "nested_call";
        case FaultKind::kReturnWithoutCall: return "return_without_call";
        case FaultKind::kMisalignedLabel: return "misaligned_label";
        case FaultKind::kInvalidArgument: return "invalid_argument";
        case FaultKind::kHang: return "hang";
    }
    return "unknown";
}

namespace detail {

std::string hex(uint32_t v) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%x", v);
    return b;
}

uint64_t nowNs() {
    return static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

void nameThisThread(const std::string& name) {
    // Linux limits thread names to 15 characters.
    pthread_setname_np(pthread_self(), name.substr(0, 15).c_str());
}

}  // namespace detail

Rsx::Impl::Impl(RsxConfig cfg) : m_cfg(std::move(cfg)), m_mem(m_cfg.localMemoryBytes) {
    m_regs.assign(cmdbuf::kRegisterSlots, 0);
    setResetState();
    m_constants = std::make_shared<std::vector<float>>(kTransformConstants * 4, 0.0f);
    if (m_cfg.programs) {
        const uint32_t n = m_cfg.rasterThreads ? m_cfg.rasterThreads : std::max(1u, std::thread::hardware_concurrency());
        RasterOptions ro;
        ro.zcull = m_cfg.zcull;
        ro.generalOnly = m_cfg.rasterPath == RasterPath::kGeneralOnly;
        ro.avx2 = m_cfg.rasterIsa != RasterIsa::kSse2 && __builtin_cpu_supports("avx2");
        m_isa = ro.avx2 ? RasterIsa::kAvx2 : RasterIsa::kSse2;
        m_raster = std::make_unique<Rasterizer>(n, m_cfg.name, ro);
    }
    m_buf.resize(detail::kPrefetchWords);
    m_trace = m_cfg.trace;
    m_frontThread = std::thread([this] { frontEndLoop(); });
    if (m_cfg.backEndThread) m_backThread = std::thread([this] { backEndLoop(); });
}

Rsx::Impl::~Impl() {
    {
        std::lock_guard lk(m_mutex);
        m_stop.store(true);
    }
    m_doorCv.notify_all();
    m_workCv.notify_all();
    m_doneCv.notify_all();
    m_frontThread.join();
    if (m_backThread.joinable()) m_backThread.join();
}

// The register file after reset: OpenGL's initial state, as libgcm's cellGcmInit leaves it
// (colour writes on, depth LESS with writes, stencil ALWAYS/KEEP with full masks, blend
// ONE/ZERO/ADD, back-face culling state CCW, depth bounds [0, 1], a 4096² scissor).
void Rsx::Impl::setResetState() {
    auto set = [&](Method m, uint32_t v, uint32_t index = 0) { m_regs[regAddr(m, index) >> 2] = v; };
    set(Method::NV4097_SET_COLOR_MASK, 0x01010101);
    set(Method::NV4097_SET_COLOR_MASK_MRT, 0xFFF0);
    set(Method::NV4097_SET_DEPTH_FUNC, g::CompareFunc::LESS);
    set(Method::NV4097_SET_DEPTH_MASK, 1);
    for (Method m : {Method::NV4097_SET_STENCIL_FUNC, Method::NV4097_SET_BACK_STENCIL_FUNC, Method::NV4097_SET_ALPHA_FUNC})
        set(m, g::CompareFunc::ALWAYS);
    for (Method m : {Method::NV4097_SET_STENCIL_MASK, Method::NV4097_SET_STENCIL_FUNC_MASK, Method::NV4097_SET_BACK_STENCIL_MASK,
                     Method::NV4097_SET_BACK_STENCIL_FUNC_MASK})
        set(m, 0xFF);
    for (Method m : {Method::NV4097_SET_STENCIL_OP_FAIL, Method::NV4097_SET_STENCIL_OP_ZFAIL, Method::NV4097_SET_STENCIL_OP_ZPASS,
                     Method::NV4097_SET_BACK_STENCIL_OP_FAIL, Method::NV4097_SET_BACK_STENCIL_OP_ZFAIL,
                     Method::NV4097_SET_BACK_STENCIL_OP_ZPASS})
        set(m, g::StencilOp::KEEP);
    set(Method::NV4097_SET_BLEND_FUNC_SFACTOR, (g::BlendFactor::ONE << 16) | g::BlendFactor::ONE);
    set(Method::NV4097_SET_BLEND_FUNC_DFACTOR, 0);
    set(Method::NV4097_SET_BLEND_EQUATION, (g::BlendEquation::FUNC_ADD << 16) | g::BlendEquation::FUNC_ADD);
    set(Method::NV4097_SET_CULL_FACE, g::CullFace::BACK);
    set(Method::NV4097_SET_FRONT_FACE, g::FrontFace::CCW);
    set(Method::NV4097_SET_SHADE_MODE, g::ShadeMode::SMOOTH);
    set(Method::NV4097_SET_DEPTH_BOUNDS_MAX, std::bit_cast<uint32_t>(1.0f));
    set(Method::NV4097_SET_CLIP_MAX, std::bit_cast<uint32_t>(1.0f));
    set(Method::NV4097_SET_SCISSOR_HORIZONTAL, 4096u << 16);
    set(Method::NV4097_SET_SCISSOR_VERTICAL, 4096u << 16);
    // cellframe has no cellGcmBindZcull: every Z24S8 zeta surface has ZCULL memory, and
    // rejection starts enabled (SET_ZCULL_EN non-zero, as RPCS3 reads it; 0 turns it off).
    set(Method::NV4097_SET_ZCULL_EN, 1);
}

void Rsx::Impl::setGetPut(uint32_t get, uint32_t put) {
    std::unique_lock lk(m_mutex);
    // Only while idle: wait for the front end to reach its idle wait (it may be starting).
    m_doneCv.wait(lk, [&] { return m_faulted.load() || (m_frontIdle && m_completed == m_pushed); });
    m_fetch = get & ~3u;
    m_get.store(m_fetch, std::memory_order_release);
    m_put.store(put & ~3u, std::memory_order_release);
    m_doorCv.notify_all();
}

void Rsx::Impl::setPut(uint32_t put) {
    m_put.store(put & ~3u, std::memory_order_release);
    { std::lock_guard lk(m_mutex); }
    m_doorCv.notify_all();
}


bool Rsx::Impl::idleLocked() const {
    return m_frontIdle && m_get.load(std::memory_order_acquire) == m_put.load(std::memory_order_acquire) &&
           m_completed == m_pushed;
}
bool Rsx::Impl::idle() const {
    std::lock_guard lk(m_mutex);
    return idleLocked();
}

WaitResult Rsx::Impl::waitIdle(std::chrono::milliseconds timeout) {
    std::unique_lock lk(m_mutex);
    // After a fault, also wait for the front end to park and the back end to finish what was
    // queued before the fault, so counters and memory are final when this returns.
    const bool done = m_doneCv.wait_for(lk, timeout, [&] {
        return idleLocked() || (m_faulted.load() && m_frontIdle && m_completed == m_pushed);
    });
    if (m_faulted.load()) return WaitResult::kFaulted;
    return done ? WaitResult::kIdle : WaitResult::kTimeout;
}

std::optional<Fault> Rsx::Impl::fault() const {
    std::lock_guard lk(m_faultMutex);
    return m_fault;
}

float Rsx::Impl::transformConstant(uint32_t index, uint32_t component) const {
    CHECK_LT(index, kTransformConstants);
    CHECK_LT(component, 4u);
    return (*m_constants)[index * 4 + component];
}

void Rsx::Impl::setFault(FaultKind kind, uint32_t get, uint32_t word, const std::string& message) {
    {
        std::lock_guard lk(m_faultMutex);
        if (m_fault) return;
        m_fault = Fault{kind, get, word, message};
    }
    {
        std::lock_guard lk(m_mutex);
        m_faulted.store(true);
    }
    if (m_trace) m_trace->instant(std::string("fault: ") + faultKindName(kind), "rsx", m_trace->nowNs());
    m_doorCv.notify_all();
    m_doneCv.notify_all();
    m_workCv.notify_all();
}

Rsx::Rsx(RsxConfig config) : m_impl(std::make_unique<Impl>(std::move(config))) {}
Rsx::~Rsx() = default;
RsxMemory& Rsx::memory() { return m_impl->memory(); }
const RsxMemory& Rsx::memory() const { return m_impl->memory(); }
const RsxConfig& Rsx::config() const { return m_impl->config(); }
void Rsx::setGetPut(uint32_t get, uint32_t put) { m_impl->setGetPut(get, put); }
void Rsx::setPut(uint32_t put) { m_impl->setPut(put); }
uint32_t Rsx::put() const { return m_impl->put(); }
uint32_t Rsx::get() const { return m_impl->get(); }
uint32_t Rsx::ref() const { return m_impl->ref(); }
WaitResult Rsx::waitIdle(std::chrono::milliseconds timeout) { return m_impl->waitIdle(timeout); }
bool Rsx::idle() const { return m_impl->idle(); }
std::optional<Fault> Rsx::fault() const { return m_impl->fault(); }
void Rsx::raiseHang(const std::string& message) { m_impl->raiseHang(message); }
RsxCounters Rsx::counters() const { return m_impl->counters(); }
RasterIsa Rsx::rasterIsa() const { return m_impl->rasterIsa(); }
uint64_t Rsx::gpuTimeNs() const { return m_impl->gpuTimeNs(); }
uint32_t Rsx::registerValue(uint32_t address) const { return m_impl->registerValue(address); }
float Rsx::transformConstant(uint32_t index, uint32_t component) const {
    return m_impl->transformConstant(index, component);
}

}  // namespace cf::gpu
