#include "rop.h"

#include <algorithm>
#include <cstring>

#include "cmdbuf/method.h"
#include "half.h"

namespace cf::gpu::raster {

namespace g = cmdbuf::gcm;

void blendFactor(uint32_t f, const float src[4], const float dst[4], const float constant[4], float out[4]) {
    for (int c = 0; c < 4; ++c) {
        const bool alpha = c == 3;
        float v;
        switch (f) {
            case g::BlendFactor::ZERO: v = 0; break;
            case g::BlendFactor::ONE: v = 1; break;
            case g::BlendFactor::SRC_COLOR: v = src[c]; break;
            case g::BlendFactor::ONE_MINUS_SRC_COLOR: v = 1 - src[c]; break;
            case g::BlendFactor::SRC_ALPHA: v = src[3]; break;
            case g::BlendFactor::ONE_MINUS_SRC_ALPHA: v = 1 - src[3]; break;
            case g::BlendFactor::DST_ALPHA: v = dst[3]; break;
            case g::BlendFactor::ONE_MINUS_DST_ALPHA: v = 1 - dst[3]; break;
            case g::BlendFactor::DST_COLOR: v = dst[c]; break;
            case g::BlendFactor::ONE_MINUS_DST_COLOR: v = 1 - dst[c]; break;
            case g::BlendFactor::SRC_ALPHA_SATURATE: v = alpha ? 1 : std::min(src[3], 1 - dst[3]); break;
            case g::BlendFactor::CONSTANT_COLOR: v = constant[c]; break;
            case g::BlendFactor::ONE_MINUS_CONSTANT_COLOR: v = 1 - constant[c]; break;
            case g::BlendFactor::CONSTANT_ALPHA: v = constant[3]; break;
            case g::BlendFactor::ONE_MINUS_CONSTANT_ALPHA: v = 1 - constant[3]; break;
            default: v = 1; break;
        }
        out[c] = v;
    }
}

float blendEquation(uint32_t eq, float s, float sf, float d, float df) {
    switch (eq) {
        case g::BlendEquation::MIN: return std::min(s, d);
        case g::BlendEquation::MAX: return std::max(s, d);
        case g::BlendEquation::FUNC_SUBTRACT: return s * sf - d * df;
        case g::BlendEquation::FUNC_REVERSE_SUBTRACT: return d * df - s * sf;
        default: return s * sf + d * df;  // FUNC_ADD (and the signed variants, unmodelled)
    }
}

void readColor(uint32_t format, const uint8_t* p, float out[4]) {
    switch (format) {
        case g::SurfaceColorFormat::F_W16Z16Y16X16: {
            uint16_t h[4];
            std::memcpy(h, p, 8);
            for (int c = 0; c < 4; ++c) out[c] = halfToFloat(h[c]);
            return;
        }
        case g::SurfaceColorFormat::F_W32Z32Y32X32: std::memcpy(out, p, 16); return;
        case g::SurfaceColorFormat::F_X32:
            std::memcpy(out, p, 4);
            out[1] = out[2] = 0;
            out[3] = 1;
            return;
        default: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            out[0] = unorm8(v >> 16);
            out[1] = unorm8(v >> 8);
            out[2] = unorm8(v);
            out[3] = unorm8(v >> 24);
            return;
        }
    }
}

void writeColor(uint32_t format, uint8_t* p, const float in[4], uint32_t mask) {
    switch (format) {
        case g::SurfaceColorFormat::F_W16Z16Y16X16: {
            uint16_t h[4];
            std::memcpy(h, p, 8);
            for (int c = 0; c < 4; ++c)
                if (mask & (1u << c)) h[c] = floatToHalf(in[c]);
            std::memcpy(p, h, 8);
            return;
        }
        case g::SurfaceColorFormat::F_W32Z32Y32X32: {
            float f[4];
            std::memcpy(f, p, 16);
            for (int c = 0; c < 4; ++c)
                if (mask & (1u << c)) f[c] = in[c];
            std::memcpy(p, f, 16);
            return;
        }
        case g::SurfaceColorFormat::F_X32:
            if (mask & 1u) std::memcpy(p, &in[0], 4);
            return;
        default: {
            if (mask == 0xF) {  // the common case: one packed store
                const uint32_t v = (toUnorm8(in[3]) << 24) | (toUnorm8(in[0]) << 16) | (toUnorm8(in[1]) << 8) | toUnorm8(in[2]);
                std::memcpy(p, &v, 4);
                return;
            }
            uint32_t v;
            std::memcpy(&v, p, 4);
            const uint32_t shift[4] = {16, 8, 0, 24};
            for (int c = 0; c < 4; ++c) {
                if (!(mask & (1u << c))) continue;
                v = (v & ~(0xFFu << shift[c])) | (toUnorm8(in[c]) << shift[c]);
            }
            std::memcpy(p, &v, 4);
            return;
        }
    }
}

uint32_t rgbaMaskFromColorMask(uint32_t m) {  // SET_COLOR_MASK: B bit 0, G 8, R 16, A 24
    return ((m >> 16) & 1u) | (((m >> 8) & 1u) << 1) | ((m & 1u) << 2) | (((m >> 24) & 1u) << 3);
}
uint32_t rgbaMaskFromMrt(uint32_t m, uint32_t target) {  // SET_COLOR_MASK_MRT: A R G B per target from bit 4
    const uint32_t b = m >> (4 * target);
    return ((b >> 1) & 1u) | (((b >> 2) & 1u) << 1) | (((b >> 3) & 1u) << 2) | ((b & 1u) << 3);
}


void ropSample(const RasterContext& rc, const Target& tg, uint8_t* dst, const float src[4]) {
    const DrawState& s = *rc.s;
    if (!tg.blend) {
        writeColor(rc.colorFormat, dst, src, tg.mask);
        return;
    }
    if (rc.blendMode != BlendMode::kGeneric && rc.colorBytes == 4 && rc.colorFormat != g::SurfaceColorFormat::F_X32) {
        // Additive light accumulation and alpha blending on 8-bit targets: the frame's common cases.
        uint32_t dv;
        std::memcpy(&dv, dst, 4);
        const float d[4] = {unorm8(dv >> 16), unorm8(dv >> 8), unorm8(dv), unorm8(dv >> 24)};
        float r[4];
        if (rc.blendMode == BlendMode::kAdditive) {
            for (int c = 0; c < 4; ++c) r[c] = src[c] + d[c];
        } else {
            const float al = src[3];
            for (int c = 0; c < 4; ++c) r[c] = src[c] * al + d[c] * (1 - al);
        }
        writeColor(rc.colorFormat, dst, r, tg.mask);
        return;
    }
    float d[4], sf[4], df[4], sfa[4], dfa[4], r[4];
    readColor(rc.colorFormat, dst, d);
    blendFactor(s.blendSrcRgb, src, d, rc.blendConstant, sf);
    blendFactor(s.blendDstRgb, src, d, rc.blendConstant, df);
    blendFactor(s.blendSrcA, src, d, rc.blendConstant, sfa);
    blendFactor(s.blendDstA, src, d, rc.blendConstant, dfa);
    for (int c = 0; c < 3; ++c) r[c] = blendEquation(s.blendEqRgb, src[c], sf[c], d[c], df[c]);
    r[3] = blendEquation(s.blendEqA, src[3], sfa[3], d[3], dfa[3]);
    writeColor(rc.colorFormat, dst, r, tg.mask);
}

}  // namespace cf::gpu::raster
