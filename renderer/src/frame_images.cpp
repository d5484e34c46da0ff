#include "frame_images.h"

#include <cmath>
#include <span>
#include <vector>

#include "common/check.h"
#include "programs.h"

namespace cf::render {

uint64_t fnv1a(const void* data, size_t bytes, uint64_t h) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 0x100000001B3ull;
    return h;
}

void readImages(const gpu::RsxMemory& mem, const Layout& layout, const RenderOptions& opt, FrameImages& out,
                uint64_t& gbufferHash) {
    const Layout& L = layout;
    const uint32_t W = opt.width, H = opt.height;
    out.width = W, out.height = H;
    auto read = [&](uint32_t offset, size_t bytes) {
        std::vector<uint32_t> v(bytes / 4);
        CHECK(mem.readLocal(offset, std::as_writable_bytes(std::span(v))));
        return v;
    };
    const std::vector<uint32_t> ldr = read(L.ldr, size_t{W} * H * 4);
    std::vector<uint16_t> hdr(size_t{W} * H * 4);  // RGBA16F
    CHECK(mem.readLocal(L.hdr, std::as_writable_bytes(std::span(hdr))));
    out.ldr.resize(size_t{W} * H * 4);
    out.hdr.resize(size_t{W} * H * 4);
    for (size_t i = 0; i < size_t{W} * H; ++i) {
        const uint32_t v = ldr[i];
        out.ldr[i * 4 + 0] = static_cast<uint8_t>(v >> 16), out.ldr[i * 4 + 1] = static_cast<uint8_t>(v >> 8);
        out.ldr[i * 4 + 2] = static_cast<uint8_t>(v), out.ldr[i * 4 + 3] = static_cast<uint8_t>(v >> 24);
        for (int c = 0; c < 3; ++c) out.hdr[i * 4 + c] = halfToFloat(hdr[i * 4 + c]);
        out.hdr[i * 4 + 3] = 1.0f;
    }
    // The G-buffer: all samples hashed, sample 0 of each pixel decoded into named channels.
    const size_t surfaceBytes = size_t{L.colorPitch} * H * L.sy;
    std::vector<uint32_t> rt[4];
    uint64_t h = 0xCBF29CE484222325ull;
    for (int i = 0; i < 4; ++i) rt[i] = read(L.rt[i], surfaceBytes), h = fnv1a(rt[i].data(), surfaceBytes, h);
    const std::vector<uint32_t> zs = read(L.zeta, surfaceBytes);
    gbufferHash = fnv1a(zs.data(), surfaceBytes, h);
    static const char* const kNames[] = {"depth", "stencil", "accum.R", "accum.G", "accum.B", "accum.intensity",
                                         "normal.X", "normal.Y", "motion.X", "motion.Y", "spec.power", "spec.intensity",
                                         "albedo.R", "albedo.G", "albedo.B", "sun.occlusion"};
    out.gbuffer.clear();
    for (const char* n : kNames) out.gbuffer.push_back({n, std::vector<float>(size_t{W} * H)});
    const uint32_t stride = L.colorPitch / 4;
    std::vector<uint32_t> sunShadow;
    if (L.sunShadow != 0) {
        sunShadow = read(L.sunShadow, surfaceBytes);
        out.gbuffer.push_back({"sun.shadow", std::vector<float>(size_t{W} * H)});
    }
    auto byte = [](uint32_t v, int shift) { return static_cast<float>((v >> shift) & 0xFF) / 255.0f; };
    for (uint32_t y = 0; y < H; ++y)
        for (uint32_t x = 0; x < W; ++x) {
            const size_t s = size_t{y} * L.sy * stride + size_t{x} * L.sx;  // sample 0
            const size_t p = size_t{y} * W + x;
            const uint32_t z = zs[s], r0 = rt[0][s], r1 = rt[1][s], r2 = rt[2][s], r3 = rt[3][s];
            float* ch[16];
            for (int i = 0; i < 16; ++i) ch[i] = &out.gbuffer[static_cast<size_t>(i)].data[p];
            *ch[0] = static_cast<float>(z >> 8) / 16777215.0f;
            *ch[1] = static_cast<float>(z & 0xFF);
            *ch[2] = byte(r0, 16) * kAccumScale, *ch[3] = byte(r0, 8) * kAccumScale, *ch[4] = byte(r0, 0) * kAccumScale;
            *ch[5] = byte(r0, 24) * kAccumScale;
            // A8R8G8B8 word 0xAARRGGBB: R,G hold X's FP16 bits (high, low), B,A hold Y's.
            const auto hx = static_cast<uint16_t>(((r1 >> 16) & 0xFF) << 8 | ((r1 >> 8) & 0xFF));
            const auto hy = static_cast<uint16_t>((r1 & 0xFF) << 8 | ((r1 >> 24) & 0xFF));
            *ch[6] = halfToFloat(hx), *ch[7] = halfToFloat(hy);
            *ch[8] = (static_cast<float>((r2 >> 16) & 0xFF) - 128.0f) / kMotionStepsPerPixel;
            *ch[9] = (static_cast<float>((r2 >> 8) & 0xFF) - 128.0f) / kMotionStepsPerPixel;
            *ch[10] = std::exp2(byte(r2, 0) * kSpecPowerLog2Range);
            *ch[11] = byte(r2, 24);
            for (int i = 0; i < 3; ++i) {
                const float g = byte(r3, 16 - 8 * i);
                *ch[12 + i] = g * g;
            }
            *ch[15] = byte(r3, 24);
            if (!sunShadow.empty()) out.gbuffer.back().data[p] = byte(sunShadow[s], 16);
        }
}

uint64_t ldrHash(const gpu::RsxMemory& mem, const Layout& layout, const RenderOptions& opt) {
    const std::vector<uint32_t> ldr = [&] {
        std::vector<uint32_t> v(size_t{opt.width} * opt.height);
        CHECK(mem.readLocal(layout.ldr, std::as_writable_bytes(std::span(v))));
        return v;
    }();
    std::vector<uint8_t> rgba(ldr.size() * 4);
    for (size_t i = 0; i < ldr.size(); ++i)
        rgba[i * 4] = static_cast<uint8_t>(ldr[i] >> 16), rgba[i * 4 + 1] = static_cast<uint8_t>(ldr[i] >> 8),
                rgba[i * 4 + 2] = static_cast<uint8_t>(ldr[i]), rgba[i * 4 + 3] = static_cast<uint8_t>(ldr[i] >> 24);
    return fnv1a(rgba.data(), rgba.size());
}

}  // namespace cf::render
