#include "blit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "cmdbuf/args.h"

namespace cf::gpu {

namespace {

namespace gcm = cmdbuf::gcm;
namespace args = cmdbuf::args;
using cmdbuf::Method;

uint32_t reg(const uint32_t* regs, Method m) { return regs[cmdbuf::methodInfo(m).address(0) / 4]; }

std::string hex(uint64_t v) {
    char buf[24];
    std::snprintf(buf, sizeof buf, "0x%llX", static_cast<unsigned long long>(v));
    return buf;
}

// The two memory context DMAs libgcm binds (CELL_GCM_CONTEXT_DMA_MEMORY_FRAME_BUFFER / HOST_BUFFER).
bool locationOf(uint32_t handle, Location* out) {
    if (handle == gcm::ContextDma::MEMORY_FRAME_BUFFER) *out = Location::kLocal;
    else if (handle == gcm::ContextDma::MEMORY_HOST_BUFFER) *out = Location::kMain;
    else return false;
    return true;
}

std::string enumOr(const char* table, uint32_t value) {
    const char* name = cmdbuf::enumName(table, value);
    return name ? std::string(name) : hex(value);
}

const char* locationName(Location l) { return l == Location::kLocal ? "local" : "main"; }

// One axis of the source lookup for destination pixel `d` (relative to IMAGE_OUT_POINT):
// blit.h's  s = in + (d + 0.5) · ratio − 0.5, with both taps clamped to the source edges.
struct Taps {
    uint32_t i0, i1;
    float frac;  // weight of i1
};

Taps axisTaps(double in, double ratio, uint32_t d, uint32_t size, bool bilinear) {
    const double s = in + (static_cast<double>(d) + 0.5) * ratio - 0.5;
    const double last = static_cast<double>(size - 1);
    if (!bilinear) {
        // ZOH: the texel whose area contains the sample point, floor(s + 0.5) (a tie, as in a
        // 2:1 step, takes the right/lower texel as GL's NEAREST does).
        const double n = std::clamp(std::floor(s + 0.5), 0.0, last);
        const auto i = static_cast<uint32_t>(n);
        return {i, i, 0.0f};
    }
    const double f = std::floor(s);
    const double c0 = std::clamp(f, 0.0, last), c1 = std::clamp(f + 1.0, 0.0, last);
    const double frac = std::clamp(s - f, 0.0, 1.0);
    return {static_cast<uint32_t>(c0), static_cast<uint32_t>(c1), static_cast<float>(frac)};
}

inline uint32_t load32(const uint8_t* p) {
    uint32_t v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

inline float channel(uint32_t texel, int shift) { return static_cast<float>((texel >> shift) & 0xFFu); }

}  // namespace

BlitState BlitState::fromRegisters(const uint32_t* regs) {
    BlitState b;
    b.srcContextDma = reg(regs, Method::NV3089_SET_CONTEXT_DMA_IMAGE);
    b.dstContextDma = reg(regs, Method::NV3062_SET_CONTEXT_DMA_IMAGE_DESTIN);
    b.contextSurface = reg(regs, Method::NV3089_SET_CONTEXT_SURFACE);
    b.operation = reg(regs, Method::NV3089_SET_OPERATION);
    // An unknown handle leaves the location at local; executeBlit rejects the handle itself.
    locationOf(b.srcContextDma, &b.srcLocation);
    locationOf(b.dstContextDma, &b.dstLocation);

    b.srcFormat = reg(regs, Method::NV3089_SET_COLOR_FORMAT);
    b.srcOffset = reg(regs, Method::NV3089_IMAGE_IN_OFFSET);
    const auto inSize = args::NV3089_IMAGE_IN_SIZE::unpack(reg(regs, Method::NV3089_IMAGE_IN_SIZE));
    b.srcWidth = inSize.width;
    b.srcHeight = inSize.height;
    const auto inFormat = args::NV3089_IMAGE_IN_FORMAT::unpack(reg(regs, Method::NV3089_IMAGE_IN_FORMAT));
    b.srcPitch = inFormat.pitch;
    b.bilinear = inFormat.interpolator == gcm::TransferInterpolator::FOH;
    const auto in = args::NV3089_IMAGE_IN::unpack(reg(regs, Method::NV3089_IMAGE_IN));
    b.inX = static_cast<float>(in.x) / 16.0f;  // 12.4 fixed point
    b.inY = static_cast<float>(in.y) / 16.0f;
    constexpr double kRatioOne = 1 << 20;
    b.dsdx = args::NV3089_DS_DX::unpack(reg(regs, Method::NV3089_DS_DX)).ratio / kRatioOne;
    b.dtdy = args::NV3089_DT_DY::unpack(reg(regs, Method::NV3089_DT_DY)).ratio / kRatioOne;

    const auto clipPoint = args::NV3089_CLIP_POINT::unpack(reg(regs, Method::NV3089_CLIP_POINT));
    const auto clipSize = args::NV3089_CLIP_SIZE::unpack(reg(regs, Method::NV3089_CLIP_SIZE));
    b.clipX = clipPoint.x;
    b.clipY = clipPoint.y;
    b.clipW = clipSize.width;
    b.clipH = clipSize.height;
    const auto outPoint = args::NV3089_IMAGE_OUT_POINT::unpack(reg(regs, Method::NV3089_IMAGE_OUT_POINT));
    const auto outSize = args::NV3089_IMAGE_OUT_SIZE::unpack(reg(regs, Method::NV3089_IMAGE_OUT_SIZE));
    b.outX = outPoint.x;
    b.outY = outPoint.y;
    b.outW = outSize.width;
    b.outH = outSize.height;

    b.dstFormat = reg(regs, Method::NV3062_SET_COLOR_FORMAT);
    b.dstPitch = args::NV3062_SET_PITCH::unpack(reg(regs, Method::NV3062_SET_PITCH)).destin;
    b.dstOffset = reg(regs, Method::NV3062_SET_OFFSET_DESTIN);
    return b;
}

BlitResult executeBlit(const BlitState& st, RsxMemory& memory) {
    BlitResult result;
    auto fail = [&](const std::string& why) {
        result.ok = false;
        result.error = "NV3089 scaled image: " + why;
        return result;
    };

    Location ignored;
    if (!locationOf(st.srcContextDma, &ignored))
        return fail("source context DMA " + hex(st.srcContextDma) + " is not MEMORY_FRAME_BUFFER or MEMORY_HOST_BUFFER");
    if (!locationOf(st.dstContextDma, &ignored))
        return fail("destination context DMA " + hex(st.dstContextDma) +
                    " is not MEMORY_FRAME_BUFFER or MEMORY_HOST_BUFFER");
    for (const Location l : {st.srcLocation, st.dstLocation})
        if (l != Location::kLocal && l != Location::kMain)
            return fail("location " + std::to_string(static_cast<uint32_t>(l)) + " is neither local nor main memory");
    if (st.contextSurface != gcm::ContextSurface::SURFACE2D)
        return fail("context surface " + enumOr("ContextSurface", st.contextSurface) +
                    " is not supported (SURFACE2D, a pitch-linear destination, is)");
    // SRCCOPY_AND is a copy masked by the clip rectangle, which every blit honours here.
    if (st.operation != gcm::TransferOperation::SRCCOPY && st.operation != gcm::TransferOperation::SRCCOPY_AND)
        return fail("operation " + enumOr("TransferOperation", st.operation) + " is not supported (SRCCOPY is)");
    if (st.srcFormat != gcm::TransferScaleFormat::A8R8G8B8 && st.srcFormat != gcm::TransferScaleFormat::X8R8G8B8)
        return fail("source format " + enumOr("TransferScaleFormat", st.srcFormat) +
                    " is not supported (A8R8G8B8 and X8R8G8B8 are)");
    if (st.dstFormat != gcm::Surface2dFormat::A8R8G8B8)
        return fail("destination format " + enumOr("Surface2dFormat", st.dstFormat) + " is not supported (A8R8G8B8 is)");

    // The pixels written: IMAGE_OUT ∩ CLIP.
    const uint64_t x0 = std::max(st.outX, st.clipX), y0 = std::max(st.outY, st.clipY);
    const uint64_t x1 = std::min(uint64_t{st.outX} + st.outW, uint64_t{st.clipX} + st.clipW);
    const uint64_t y1 = std::min(uint64_t{st.outY} + st.outH, uint64_t{st.clipY} + st.clipH);
    if (x0 >= x1 || y0 >= y1) return result;  // clipped away: nothing is read or written
    const uint64_t cols = x1 - x0, rows = y1 - y0;

    constexpr uint64_t kBpp = 4;
    if (st.srcWidth == 0 || st.srcHeight == 0) return fail("source image is empty (IMAGE_IN_SIZE 0)");
    if (st.srcHeight > 1 && st.srcPitch < st.srcWidth * kBpp)
        return fail("source pitch " + std::to_string(st.srcPitch) + " is less than a row of " +
                    std::to_string(st.srcWidth * kBpp) + " bytes");
    if (rows > 1 && st.dstPitch < cols * kBpp)
        return fail("destination pitch " + std::to_string(st.dstPitch) + " is less than a row of " +
                    std::to_string(cols * kBpp) + " bytes");

    // Every byte either side may touch, checked before anything is written. The whole source
    // image is required: clamping can reach any of its edges.
    const uint64_t srcBytes = uint64_t{st.srcPitch} * (st.srcHeight - 1) + st.srcWidth * kBpp;
    const uint8_t* src = memory.translate(st.srcLocation, st.srcOffset, srcBytes);
    if (!src)
        return fail("source " + std::string(locationName(st.srcLocation)) + " memory [" + hex(st.srcOffset) + ", " +
                    hex(st.srcOffset + srcBytes) + ") is outside the simulated memory");
    const uint64_t dstStart = st.dstOffset + y0 * st.dstPitch + x0 * kBpp;
    const uint64_t dstBytes = (rows - 1) * st.dstPitch + cols * kBpp;
    uint8_t* dst = dstStart <= UINT32_MAX ? memory.translate(st.dstLocation, static_cast<uint32_t>(dstStart), dstBytes) : nullptr;
    if (!dst)
        return fail("destination " + std::string(locationName(st.dstLocation)) + " memory [" + hex(dstStart) + ", " +
                    hex(dstStart + dstBytes) + ") is outside the simulated memory");
    // The hardware gives no ordering for an in-place scaled blit; refusing it keeps results
    // independent of the traversal order.
    if (src < dst + dstBytes && dst < src + srcBytes) return fail("source and destination memory overlap");

    const bool forceOpaque = st.srcFormat == gcm::TransferScaleFormat::X8R8G8B8;  // X8: alpha undefined → 1
    const uint32_t opaque = forceOpaque ? 0xFF000000u : 0u;
    // The horizontal taps depend on the column only: computed once per blit, not per pixel.
    std::vector<Taps> xTaps(cols);
    bool halfX = true;  // every column's weight is exactly 1/2 (the 2:1 resolve)
    for (uint64_t x = x0; x < x1; ++x) {
        xTaps[x - x0] = axisTaps(st.inX, st.dsdx, static_cast<uint32_t>(x - st.outX), st.srcWidth, st.bilinear);
        halfX &= xTaps[x - x0].frac == 0.5f;
    }
    for (uint64_t y = y0; y < y1; ++y) {
        const Taps t = axisTaps(st.inY, st.dtdy, static_cast<uint32_t>(y - st.outY), st.srcHeight, st.bilinear);
        const uint8_t* row0 = src + uint64_t{t.i0} * st.srcPitch;
        const uint8_t* row1 = src + uint64_t{t.i1} * st.srcPitch;
        uint8_t* out = dst + (y - y0) * st.dstPitch;
        if (!st.bilinear) {
            for (uint64_t i = 0; i < cols; ++i, out += kBpp) {
                const uint32_t texel = load32(row0 + xTaps[i].i0 * kBpp) | opaque;
                std::memcpy(out, &texel, sizeof texel);
            }
        } else if (halfX && t.frac == 0.5f) {
            // Both weights 1/2: the float filter below is exact here (every intermediate is a
            // multiple of 1/4 below 256) and comes to floor((c00 + c10 + c01 + c11) / 4 + 1/2),
            // computed for all four channels at once in 16-bit fields.
            for (uint64_t i = 0; i < cols; ++i, out += kBpp) {
                const Taps& s = xTaps[i];
                const uint32_t c00 = load32(row0 + s.i0 * kBpp), c10 = load32(row0 + s.i1 * kBpp);
                const uint32_t c01 = load32(row1 + s.i0 * kBpp), c11 = load32(row1 + s.i1 * kBpp);
                constexpr uint32_t kEven = 0x00FF00FFu;
                const uint32_t even = (c00 & kEven) + (c10 & kEven) + (c01 & kEven) + (c11 & kEven) + 0x00020002u;
                const uint32_t odd = ((c00 >> 8) & kEven) + ((c10 >> 8) & kEven) + ((c01 >> 8) & kEven) + ((c11 >> 8) & kEven) + 0x00020002u;
                const uint32_t texel = ((even >> 2) & kEven) | (((odd >> 2) & kEven) << 8) | opaque;
                std::memcpy(out, &texel, sizeof texel);
            }
        } else {
            for (uint64_t i = 0; i < cols; ++i, out += kBpp) {
                const Taps& s = xTaps[i];
                // FOH: bilinear in float per channel, rounded to nearest (a 2:1 step averages
                // exactly: (a + b) / 2 rounds half up).
                const uint32_t c00 = load32(row0 + s.i0 * kBpp), c10 = load32(row0 + s.i1 * kBpp);
                const uint32_t c01 = load32(row1 + s.i0 * kBpp), c11 = load32(row1 + s.i1 * kBpp);
                uint32_t texel = 0;
                for (int shift = 0; shift < 32; shift += 8) {
                    const float top = channel(c00, shift) + (channel(c10, shift) - channel(c00, shift)) * s.frac;
                    const float bottom = channel(c01, shift) + (channel(c11, shift) - channel(c01, shift)) * s.frac;
                    const float value = std::clamp(top + (bottom - top) * t.frac + 0.5f, 0.0f, 255.0f);
                    texel |= static_cast<uint32_t>(value) << shift;
                }
                texel |= opaque;
                std::memcpy(out, &texel, sizeof texel);
            }
        }
    }
    result.pixels = cols * rows;
    return result;
}

}  // namespace cf::gpu
