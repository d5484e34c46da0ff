// The method-handler table: every RSX method whose write does more than set its register, with
// the member function that does it. The front end writes every data word into the register file
// and then calls the method's handler, if it has one (Rsx::Impl::onMethod); a method without one
// is a plain register write, read later through the register file (draw state, blits, …). This
// table is the only list of methods with side effects.
//
// A handler runs on the front-end thread when the FIFO reaches the word. It validates the
// argument (a fault names the method and the value), does what must happen now (the command
// label, a semaphore acquire, SET_REFERENCE's wait, draw assembly, transform constants) and
// queues what the back end does in order (draws, clears, reports, back-end labels, blits).
#include <algorithm>
#include <cstring>

#include "cmdbuf/args.h"
#include "rsx_impl.h"

namespace cf::gpu {

using cmdbuf::Method;
using detail::BackEndOp;
using detail::bump;
using detail::Condition;
using detail::hex;
namespace g = cmdbuf::gcm;
namespace args = cmdbuf::args;

// Building the table at compile time makes a method listed twice a compile error (the throw is
// not a constant expression), as cmdbuf's register table does for two methods on one register.
constexpr std::array<Rsx::Impl::Handler, cmdbuf::kMethodCount> Rsx::Impl::buildHandlerTable() {
    struct Entry {
        Method method;
        Handler handler;
    };
    constexpr Entry kEntries[] = {
        // Channel (NV406E): the puller.
        {Method::NV406E_SET_REFERENCE, &Impl::setReference},
        {Method::NV406E_SET_CONTEXT_DMA_SEMAPHORE, &Impl::contextDmaSemaphore},
        {Method::NV406E_SEMAPHORE_OFFSET, &Impl::semaphoreOffset},
        {Method::NV406E_SEMAPHORE_ACQUIRE, &Impl::semaphoreAcquire},
        {Method::NV406E_SEMAPHORE_RELEASE, &Impl::commandLabel},
        // 3D (NV4097): labels, reports and conditional rendering.
        {Method::NV4097_SET_CONTEXT_DMA_SEMAPHORE, &Impl::contextDmaSemaphore},
        {Method::NV4097_SET_CONTEXT_DMA_REPORT, &Impl::contextDmaReport},
        {Method::NV4097_SET_SEMAPHORE_OFFSET, &Impl::semaphoreOffset},
        {Method::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE, &Impl::backEndLabel},
        {Method::NV4097_TEXTURE_READ_SEMAPHORE_RELEASE, &Impl::backEndLabel},
        {Method::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE, &Impl::zpassEnable},
        {Method::NV4097_CLEAR_REPORT_VALUE, &Impl::clearReport},
        {Method::NV4097_GET_REPORT, &Impl::getReport},
        {Method::NV4097_SET_RENDER_ENABLE, &Impl::renderEnable},
        {Method::NV4097_WAIT_FOR_IDLE, &Impl::waitForIdle},
        // Draws, clears, constants.
        {Method::NV4097_SET_BEGIN_END, &Impl::setBeginEnd},
        {Method::NV4097_DRAW_ARRAYS, &Impl::drawRange},
        {Method::NV4097_DRAW_INDEX_ARRAY, &Impl::drawRange},
        {Method::NV4097_INLINE_ARRAY, &Impl::inlineVertices},
        {Method::NV4097_ARRAY_ELEMENT16, &Impl::inlineVertices},
        {Method::NV4097_ARRAY_ELEMENT32, &Impl::inlineVertices},
        {Method::NV4097_CLEAR_SURFACE, &Impl::clearSurface},
        {Method::NV4097_SET_TRANSFORM_CONSTANT, &Impl::loadTransformConstant},
        {Method::NV4097_SET_INDEX_ARRAY_DMA, &Impl::indexArrayDma},
        {Method::NV4097_INVALIDATE_ZCULL, &Impl::invalidateZcull},
        // 2D (NV3089): writing IMAGE_IN starts the blit.
        {Method::NV3089_IMAGE_IN, &Impl::imageIn},
    };
    std::array<Handler, cmdbuf::kMethodCount> t{};
    for (const Entry& e : kEntries) {
        if (t[static_cast<size_t>(e.method)] != nullptr) throw "a method is listed twice in the handler table";
        t[static_cast<size_t>(e.method)] = e.handler;
    }
    return t;
}
constinit const std::array<Rsx::Impl::Handler, cmdbuf::kMethodCount> Rsx::Impl::kHandlers = buildHandlerTable();

// ---- helpers ------------------------------------------------------------------------------
bool Rsx::Impl::checkLabelOffset(size_t at, Method m, uint32_t offset) {
    if (RsxMemory::validLabelOffset(offset)) return true;
    return fail(FaultKind::kMisalignedLabel, at,
                std::string(cmdbuf::methodInfo(m).name) + " " + hex(offset) +
                    ": labels are 16-byte aligned offsets in the 4 KB semaphore area");
}

Location Rsx::Impl::reportLocation() const {
    return reg(Method::NV4097_SET_CONTEXT_DMA_REPORT) == g::ContextDma::REPORT_LOCATION_MAIN ? Location::kMain
                                                                                            : Location::kLocal;
}
bool Rsx::Impl::validReport(Location loc, uint32_t offset) {
    if (loc == Location::kLocal) return RsxMemory::validReportOffset(offset);
    return offset % kReportStride == 0 && offset < (1u << 24) && m_mem.translateIo(kMainReportIoBase + offset, 16);
}

std::shared_ptr<DrawState> Rsx::Impl::snapshot() {
    auto st = std::make_shared<DrawState>();
    DrawState::decode(m_regs.data(), *st);
    st->constants = m_constants;
    m_constantsShared = true;
    return st;
}

Condition Rsx::Impl::condition() {
    Condition c = m_condition;
    if (m_cfg.conditional == ConditionalEvaluation::kFrontEnd && c.mode == g::RenderEnableMode::conditional) {
        c.decided = true;
        c.pass = reportValue(c.location, c.offset) != 0;  // memory as it is now
    }
    return c;
}

uint64_t Rsx::Impl::clearBytes(uint32_t mask) const {
    const auto clipH = args::NV4097_SET_SURFACE_CLIP_HORIZONTAL::unpack(reg(Method::NV4097_SET_SURFACE_CLIP_HORIZONTAL));
    const auto clipV = args::NV4097_SET_SURFACE_CLIP_VERTICAL::unpack(reg(Method::NV4097_SET_SURFACE_CLIP_VERTICAL));
    const uint64_t pixels = uint64_t{clipH.width} * clipV.height;
    const uint64_t perPixel = ((mask & 0x3u) ? 4 : 0) + ((mask & 0xF0u) ? 4 : 0);
    return pixels * perPixel;
}

bool Rsx::Impl::beginEnd(size_t at, uint32_t primitive) {
    if (primitive != g::Primitive::END) {
        if (primitive > g::Primitive::POLYGON)
            return fail(FaultKind::kInvalidArgument, at, "SET_BEGIN_END primitive " + std::to_string(primitive));
        if (m_draw.open) return fail(FaultKind::kInvalidArgument, at, "SET_BEGIN_END while a primitive is open");
        m_draw = detail::OpenDraw{};
        m_drawReads.clear();
        m_draw.open = true;
        m_draw.info.primitive = primitive;
        return true;
    }
    if (!m_draw.open) return fail(FaultKind::kInvalidArgument, at, "SET_BEGIN_END END with no primitive open");
    m_draw.open = false;
    if (m_draw.info.vertexCount == 0) return true;  // nothing to draw
    if (!m_draw.info.inlineVertices && !validateArrays(at)) return false;
    BackEndOp op{BackEndOp::Kind::kDraw};
    op.get = addressOf(at);
    if (m_raster) {
        if (m_draw.info.inlineVertices)
            return fail(FaultKind::kInvalidArgument, at, "INLINE_ARRAY / ARRAY_ELEMENT draws are not rasterized");
        const uint32_t slot = reg(Method::NV4097_SET_TRANSFORM_PROGRAM_START);
        if (!m_cfg.programs->vertex(slot))
            return fail(FaultKind::kInvalidArgument, at, "no vertex program is registered at slot " + std::to_string(slot));
        op.state = snapshot();
        op.state->primitive = m_draw.info.primitive;
        op.state->indexed = m_draw.info.indexed;
        op.state->ranges = std::move(m_draw.ranges);
    }
    op.reads = std::move(m_drawReads);
    m_drawReads.clear();
    op.draw = m_draw.info;
    op.draw.sequence = m_drawSequence++;
    op.condition = condition();
    return push(at, std::move(op));
}

// A draw may only fetch memory that exists: every enabled vertex attribute over the vertex
// range, and the index range of an indexed draw.
bool Rsx::Impl::validateArrays(size_t at) {
    uint32_t minVertex = m_draw.minFirst, maxVertex = m_draw.maxEnd - 1;
    if (m_draw.info.indexed) {
        const auto dma = args::NV4097_SET_INDEX_ARRAY_DMA::unpack(reg(Method::NV4097_SET_INDEX_ARRAY_DMA));
        const uint32_t base = reg(Method::NV4097_SET_INDEX_ARRAY_ADDRESS);
        const uint32_t size = dma.type == g::IndexType::U16 ? 2 : 4;
        const Location loc = dma.location == g::Location::MAIN ? Location::kMain : Location::kLocal;
        const uint64_t first = uint64_t{base} + uint64_t{m_draw.minFirst} * size;
        const uint64_t bytes = uint64_t{m_draw.maxEnd - m_draw.minFirst} * size;
        const uint8_t* p = first <= UINT32_MAX ? m_mem.translate(loc, static_cast<uint32_t>(first), bytes) : nullptr;
        if (p && m_cfg.observer) m_drawReads.push_back({loc, static_cast<uint32_t>(first), static_cast<uint32_t>(bytes)});
        if (!p)
            return fail(FaultKind::kBadAddress, at,
                        "index array " + hex(base) + " (" + (loc == Location::kMain ? "main" : "local") +
                            ") does not hold indices " + std::to_string(m_draw.minFirst) + ".." +
                            std::to_string(m_draw.maxEnd - 1));
        minVertex = UINT32_MAX;
        maxVertex = 0;
        for (uint64_t i = 0; i < bytes / size; ++i) {
            uint32_t v;
            if (size == 2) {
                uint16_t s;
                std::memcpy(&s, p + i * 2, 2);
                v = s;
            } else {
                std::memcpy(&v, p + i * 4, 4);
            }
            minVertex = std::min(minVertex, v);
            maxVertex = std::max(maxVertex, v);
        }
        const uint32_t baseIndex = reg(Method::NV4097_SET_VERTEX_DATA_BASE_INDEX);
        minVertex += baseIndex;
        maxVertex += baseIndex;
    }
    bool anyArray = false;
    const uint32_t baseOffset = reg(Method::NV4097_SET_VERTEX_DATA_BASE_OFFSET);
    for (uint32_t i = 0; i < 16; ++i) {
        const auto fmt = args::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT::unpack(reg(Method::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT, i));
        if (fmt.size == 0) continue;  // attribute disabled
        anyArray = true;
        uint32_t component = 0;
        switch (fmt.type) {
            case g::VertexType::F:
            case g::VertexType::CMP: component = 4; break;
            case g::VertexType::S1:
            case g::VertexType::SF:
            case g::VertexType::S32K: component = 2; break;
            case g::VertexType::UB:
            case g::VertexType::UB256: component = 1; break;
            default:
                return fail(FaultKind::kInvalidArgument, at,
                            "vertex attribute " + std::to_string(i) + " has type " + std::to_string(fmt.type));
        }
        const uint32_t element = fmt.type == g::VertexType::CMP ? 4 : component * fmt.size;
        const auto off = args::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET::unpack(reg(Method::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET, i));
        const Location loc = off.location == g::Location::MAIN ? Location::kMain : Location::kLocal;
        const uint64_t lo = uint64_t{off.offset} + baseOffset + uint64_t{minVertex} * fmt.stride;
        const uint64_t hi = uint64_t{off.offset} + baseOffset + uint64_t{maxVertex} * fmt.stride + element;
        const bool inside = lo <= UINT32_MAX && m_mem.translate(loc, static_cast<uint32_t>(lo), hi - lo);
        if (inside && m_cfg.observer) m_drawReads.push_back({loc, static_cast<uint32_t>(lo), static_cast<uint32_t>(hi - lo)});
        if (!inside)
            return fail(FaultKind::kBadAddress, at,
                        "vertex attribute " + std::to_string(i) + " at " + hex(off.offset) + " (" +
                            (loc == Location::kMain ? "main" : "local") + ", stride " + std::to_string(fmt.stride) +
                            ") does not hold vertices " + std::to_string(minVertex) + ".." + std::to_string(maxVertex));
    }
    if (!anyArray) return fail(FaultKind::kInvalidArgument, at, "draw with no vertex array enabled");
    return true;
}

// ---- the handlers, in table order -----------------------------------------------------------
bool Rsx::Impl::setReference(size_t at, const cmdbuf::MethodCall& c) {
    if (!drain(at, "SET_REFERENCE")) return false;
    m_ref.store(c.value, std::memory_order_release);
    return true;
}

bool Rsx::Impl::contextDmaSemaphore(size_t at, const cmdbuf::MethodCall& c) {
    if (c.value == g::ContextDma::SEMAPHORE_RW || c.value == g::ContextDma::SEMAPHORE_R) return true;
    return fail(FaultKind::kInvalidArgument, at, "semaphore context DMA " + hex(c.value) + " is not SEMAPHORE_RW/R");
}

bool Rsx::Impl::contextDmaReport(size_t at, const cmdbuf::MethodCall& c) {
    if (c.value == g::ContextDma::REPORT_LOCATION_LOCAL || c.value == g::ContextDma::REPORT_LOCATION_MAIN) return true;
    return fail(FaultKind::kInvalidArgument, at, "report context DMA " + hex(c.value) + " is not a report location");
}

bool Rsx::Impl::semaphoreOffset(size_t at, const cmdbuf::MethodCall& c) { return checkLabelOffset(at, c.method, c.value); }

bool Rsx::Impl::semaphoreAcquire(size_t at, const cmdbuf::MethodCall& c) {
    return acquire(at, reg(Method::NV406E_SEMAPHORE_OFFSET), c.value);
}

bool Rsx::Impl::commandLabel(size_t at, const cmdbuf::MethodCall& c) {
    const uint32_t off = reg(Method::NV406E_SEMAPHORE_OFFSET);
    if (!checkLabelOffset(at, Method::NV406E_SEMAPHORE_OFFSET, off)) return false;
    m_mem.labelAt(off).store(c.value, std::memory_order_release);  // the command label: now
    bump(m_counters.commandLabelWrites);
    if (m_cfg.observer) m_cfg.observer->onLabelWrite(off / kLabelStride, c.value, LabelWriter::kCommand);
    return true;
}

// BACK_END_WRITE_SEMAPHORE_RELEASE and TEXTURE_READ_SEMAPHORE_RELEASE.
bool Rsx::Impl::backEndLabel(size_t at, const cmdbuf::MethodCall& c) {
    const uint32_t off = reg(Method::NV4097_SET_SEMAPHORE_OFFSET);
    if (!checkLabelOffset(at, Method::NV4097_SET_SEMAPHORE_OFFSET, off)) return false;
    const bool backEnd = c.method == Method::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE;
    BackEndOp op{backEnd ? BackEndOp::Kind::kBackEndLabel : BackEndOp::Kind::kTextureLabel};
    op.a = off;
    op.b = backEnd ? backEndSemaphoreValue(c.value) : c.value;
    // The back end is idle: every earlier operation is complete, so the label lands
    // now, in the front end, without handing it to the back-end thread and waking it.
    // The ordering is the same (a fence per block costs what one per frame does).
    if (m_cfg.backEndThread && backEndIdle()) {
        executeOp(op);
        return true;
    }
    return push(at, std::move(op));
}

bool Rsx::Impl::zpassEnable(size_t at, const cmdbuf::MethodCall& c) {
    BackEndOp op{BackEndOp::Kind::kZpassEnable};
    op.a = c.value & 1u;
    return push(at, std::move(op));
}

bool Rsx::Impl::clearReport(size_t at, const cmdbuf::MethodCall& c) {
    if (c.value < g::ReportType::ZPASS_PIXEL_CNT || c.value > g::ReportType::ZCULL_STATS3)
        return fail(FaultKind::kInvalidArgument, at, "CLEAR_REPORT_VALUE type " + std::to_string(c.value));
    return push(at, BackEndOp{BackEndOp::Kind::kClearReport, c.value});
}

bool Rsx::Impl::getReport(size_t at, const cmdbuf::MethodCall& c) {
    const auto r = args::NV4097_GET_REPORT::unpack(c.value);
    if (r.type < g::ReportType::ZPASS_PIXEL_CNT || r.type > g::ReportType::ZCULL_STATS3)
        return fail(FaultKind::kInvalidArgument, at, "GET_REPORT type " + std::to_string(r.type));
    const Location loc = reportLocation();
    if (!validReport(loc, r.offset))
        return fail(FaultKind::kBadAddress, at, "GET_REPORT offset " + hex(r.offset) + " is not a report entry");
    BackEndOp op{BackEndOp::Kind::kGetReport, r.offset, r.type, loc};
    return push(at, std::move(op));
}

bool Rsx::Impl::renderEnable(size_t at, const cmdbuf::MethodCall& c) {
    const auto r = args::NV4097_SET_RENDER_ENABLE::unpack(c.value);
    if (r.mode != g::RenderEnableMode::always && r.mode != g::RenderEnableMode::conditional)
        return fail(FaultKind::kInvalidArgument, at, "SET_RENDER_ENABLE mode " + std::to_string(r.mode));
    const Location loc = reportLocation();
    if (r.mode == g::RenderEnableMode::conditional && !validReport(loc, r.report))
        return fail(FaultKind::kBadAddress, at, "SET_RENDER_ENABLE report " + hex(r.report) + " is not a report entry");
    m_condition = Condition{r.mode, r.report, loc};
    return true;
}

bool Rsx::Impl::waitForIdle(size_t at, const cmdbuf::MethodCall&) { return drain(at, "WAIT_FOR_IDLE"); }

bool Rsx::Impl::setBeginEnd(size_t at, const cmdbuf::MethodCall& c) { return beginEnd(at, c.value); }

// DRAW_ARRAYS and DRAW_INDEX_ARRAY.
bool Rsx::Impl::drawRange(size_t at, const cmdbuf::MethodCall& c) {
    if (!m_draw.open)
        return fail(FaultKind::kInvalidArgument, at, std::string(cmdbuf::methodInfo(c.method).name) + " outside SET_BEGIN_END");
    const bool indexed = c.method == Method::NV4097_DRAW_INDEX_ARRAY;
    if (m_draw.info.ranges > 0 && m_draw.info.indexed != indexed)
        return fail(FaultKind::kInvalidArgument, at, "DRAW_ARRAYS and DRAW_INDEX_ARRAY mixed in one primitive");
    const auto d = args::NV4097_DRAW_ARRAYS::unpack(c.value);
    if (m_draw.info.ranges == 0) m_draw.info.firstVertex = d.first;
    m_draw.info.indexed = indexed;
    ++m_draw.info.ranges;
    if (m_raster) m_draw.ranges.push_back({d.first, d.count});
    m_draw.info.vertexCount += d.count;
    m_draw.minFirst = std::min(m_draw.minFirst, d.first);
    m_draw.maxEnd = std::max(m_draw.maxEnd, d.first + d.count);
    return true;
}

// INLINE_ARRAY, ARRAY_ELEMENT16 and ARRAY_ELEMENT32.
bool Rsx::Impl::inlineVertices(size_t at, const cmdbuf::MethodCall& c) {
    if (!m_draw.open)
        return fail(FaultKind::kInvalidArgument, at, std::string(cmdbuf::methodInfo(c.method).name) + " outside SET_BEGIN_END");
    m_draw.info.inlineVertices = true;
    m_draw.info.vertexCount += c.method == Method::NV4097_ARRAY_ELEMENT16 ? 2 : 1;
    return true;
}

bool Rsx::Impl::clearSurface(size_t at, const cmdbuf::MethodCall& c) {
    BackEndOp op{BackEndOp::Kind::kClear, c.value & 0xF3u};
    op.get = addressOf(at);
    if (m_raster) {
        op.state = snapshot();
        op.state->clearMask = c.value & 0xF3u;
    }
    op.condition = condition();
    op.clearBytes = clearBytes(c.value);
    return push(at, std::move(op));
}

bool Rsx::Impl::loadTransformConstant(size_t at, const cmdbuf::MethodCall& c) {
    const uint32_t slot = reg(Method::NV4097_SET_TRANSFORM_CONSTANT_LOAD) + c.index / 4;
    if (slot >= kTransformConstants)
        return fail(FaultKind::kInvalidArgument, at,
                    "transform constant " + std::to_string(slot) + " (of " + std::to_string(kTransformConstants) + ")");
    // Copy on write: queued draws keep the constants they were issued with.
    // A queued draw may still read the constants it was issued with: once any draw took
    // them, the next write copies first. (use_count() is a relaxed read; it would not
    // order this write after the back end's last read of the old buffer.)
    if (m_constantsShared) {
        m_constants = std::make_shared<std::vector<float>>(*m_constants);
        m_constantsShared = false;
    }
    (*m_constants)[slot * 4 + c.index % 4] = std::bit_cast<float>(c.value);
    return true;
}

bool Rsx::Impl::indexArrayDma(size_t at, const cmdbuf::MethodCall& c) {
    const auto d = args::NV4097_SET_INDEX_ARRAY_DMA::unpack(c.value);
    if (d.location > g::Location::MAIN || d.type > g::IndexType::U16)
        return fail(FaultKind::kInvalidArgument, at, "SET_INDEX_ARRAY_DMA " + hex(c.value));
    return true;
}

bool Rsx::Impl::invalidateZcull(size_t at, const cmdbuf::MethodCall&) {
    return push(at, BackEndOp{BackEndOp::Kind::kInvalidateZcull});
}

bool Rsx::Impl::imageIn(size_t at, const cmdbuf::MethodCall&) {
    // Writing IMAGE_IN starts the scaled blit with the NV3089/NV3062 state as it is now.
    BackEndOp op{BackEndOp::Kind::kBlit};
    op.get = addressOf(at);
    op.blit = std::make_shared<BlitState>(BlitState::fromRegisters(m_regs.data()));
    return push(at, std::move(op));
}

}  // namespace cf::gpu
