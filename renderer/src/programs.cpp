#include "programs.h"

#include <algorithm>
#include <cmath>

#include "common/half.h"
#include "grain.h"

namespace cf::render {

uint16_t floatToHalf(float f) { return cf::floatToHalf(f); }
float halfToFloat(uint16_t h) { return cf::halfToFloat(h); }

namespace {

using gpu::FragmentQuad;
using gpu::VertexIn;
using gpu::VertexOut;

inline float dot4(const float* row, const float* v) { return row[0] * v[0] + row[1] * v[1] + row[2] * v[2] + row[3] * v[3]; }
inline float dot3(const float* row, const float* v) { return row[0] * v[0] + row[1] * v[1] + row[2] * v[2]; }
inline const float* constant(const float* c, uint32_t slot) { return c + slot * 4; }

// Shared by both geometry vertex programs: position, uv, view normal and tangent, the current and
// previous clip positions (motion vectors).
//   v0 = uv   v1 = view normal   v2 = view tangent (w = bitangent sign)
//   v3 = clip x, y, w   v4 = previous clip x, y, w   v5 = indirect irradiance rgb, sun visibility
void geometryCommon(const VertexIn& in, const float* c, VertexOut& out) {
    const float p[4] = {in.attr[kAttrPosition][0], in.attr[kAttrPosition][1], in.attr[kAttrPosition][2], 1.0f};
    for (int i = 0; i < 4; ++i) out.position[i] = dot4(constant(c, kCMvp + static_cast<uint32_t>(i)), p);
    float prev[4];
    for (int i = 0; i < 4; ++i) prev[i] = dot4(constant(c, kCPrevMvp + static_cast<uint32_t>(i)), p);
    out.varyings[0][0] = in.attr[kAttrUv][0];
    out.varyings[0][1] = in.attr[kAttrUv][1];
    out.varyings[0][2] = out.varyings[0][3] = 0.0f;
    for (int i = 0; i < 3; ++i) {
        out.varyings[1][i] = dot3(constant(c, kCNormalView + static_cast<uint32_t>(i)), in.attr[kAttrNormal]);
        out.varyings[2][i] = dot3(constant(c, kCNormalView + static_cast<uint32_t>(i)), in.attr[kAttrTangent]);
    }
    out.varyings[1][3] = 0.0f;
    out.varyings[2][3] = in.attr[kAttrTangent][3] < 0.0f ? -1.0f : 1.0f;
    out.varyings[3][0] = out.position[0], out.varyings[3][1] = out.position[1], out.varyings[3][2] = out.position[3];
    out.varyings[3][3] = 0.0f;
    out.varyings[4][0] = prev[0], out.varyings[4][1] = prev[1], out.varyings[4][2] = prev[3], out.varyings[4][3] = 0.0f;
}

void vpGeometryStatic(const VertexIn& in, const float* c, VertexOut& out) {
    geometryCommon(in, c, out);
    for (int i = 0; i < 4; ++i) out.varyings[5][i] = in.attr[kAttrBaked][i];
}

// Irradiance from the object's SH (Ramamoorthi & Hanrahan), evaluated at the world normal, into
// out[0..2]; out[3] = the object's baked sun visibility.
void shIrradiance(const VertexIn& in, const float* c, float out[4]) {
    float n[3];
    for (int i = 0; i < 3; ++i) n[i] = dot3(constant(c, kCNormalWorld + static_cast<uint32_t>(i)), in.attr[kAttrNormal]);
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (len > 0) n[0] /= len, n[1] /= len, n[2] /= len;
    const float x = n[0], y = n[1], z = n[2];
    constexpr float a0 = 3.141593f, a1 = 2.094395f, a2 = 0.785398f;
    const float basis[9] = {a0 * 0.282095f,
                            a1 * 0.488603f * y, a1 * 0.488603f * z, a1 * 0.488603f * x,
                            a2 * 1.092548f * x * y, a2 * 1.092548f * y * z, a2 * 0.315392f * (3.0f * z * z - 1.0f),
                            a2 * 1.092548f * x * z, a2 * 0.546274f * (x * x - y * y)};
    for (int ch = 0; ch < 3; ++ch) {
        float e = 0.0f;
        for (uint32_t k = 0; k < 9; ++k) e += constant(c, kCSh + k)[ch] * basis[k];
        out[ch] = std::max(e, 0.0f);
    }
    out[3] = constant(c, kCSunVisibility)[0];
}

void vpGeometryDynamic(const VertexIn& in, const float* c, VertexOut& out) {
    geometryCommon(in, c, out);
    shIrradiance(in, c, out.varyings[5]);
}

// The transparent pass's vertex programs: clip position, and for the forward lighting
//   v0 = uv   v1 = view normal   v2 = view position   v3 = indirect irradiance rgb, sun visibility
template <bool kDynamic>
void vpForward(const VertexIn& in, const float* c, VertexOut& out) {
    const float p[4] = {in.attr[kAttrPosition][0], in.attr[kAttrPosition][1], in.attr[kAttrPosition][2], 1.0f};
    for (int i = 0; i < 4; ++i) out.position[i] = dot4(constant(c, kCMvp + static_cast<uint32_t>(i)), p);
    out.varyings[0][0] = in.attr[kAttrUv][0];
    out.varyings[0][1] = in.attr[kAttrUv][1];
    out.varyings[0][2] = out.varyings[0][3] = 0.0f;
    for (int i = 0; i < 3; ++i) {
        out.varyings[1][i] = dot3(constant(c, kCNormalView + static_cast<uint32_t>(i)), in.attr[kAttrNormal]);
        out.varyings[2][i] = dot4(constant(c, kCModelView + static_cast<uint32_t>(i)), p);
    }
    out.varyings[1][3] = out.varyings[2][3] = 0.0f;
    if constexpr (kDynamic) shIrradiance(in, c, out.varyings[3]);
    else
        for (int i = 0; i < 4; ++i) out.varyings[3][i] = in.attr[kAttrBaked][i];
}

void vpFullScreen(const VertexIn& in, const float*, VertexOut& out) {
    out.position[0] = in.attr[0][0];
    out.position[1] = in.attr[0][1];
    out.position[2] = in.attr[0][2];  // the sky sits at the far plane: z = w
    out.position[3] = 1.0f;
    out.varyings[0][0] = in.attr[0][0] * 0.5f + 0.5f;
    out.varyings[0][1] = 0.5f - in.attr[0][1] * 0.5f;
    out.varyings[0][2] = out.varyings[0][3] = 0.0f;
}

// sRGB-encoded texel → linear (a cubic fit of the sRGB curve, max error < 0.3%).
inline float srgbToLinear(float c) { return c * (c * (c * 0.305306011f + 0.682171111f) + 0.012522878f); }
inline float saturate(float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; }
inline float byteOf(uint32_t b) { return static_cast<float>(b) * (1.0f / 255.0f); }

template <bool kMasked>
void fpGBuffer(FragmentQuad& q) {
    const float* k = q.constants;
    const bool hasAlbedo = k[10] > 0.5f, hasNormal = k[11] > 0.5f;
    float albedoTex[4][4], normalTex[4][4];
    if (hasAlbedo) gpu::quadSample(q, 0, q.varyings[0][0], q.varyings[0][1], albedoTex);
    if (hasNormal) gpu::quadSample(q, 1, q.varyings[0][0], q.varyings[0][1], normalTex);
    for (int p = 0; p < 4; ++p) {
        float albedo[3] = {k[0], k[1], k[2]};
        float alpha = k[3];
        if (hasAlbedo) {
            for (int i = 0; i < 3; ++i) albedo[i] *= srgbToLinear(albedoTex[p][i]);
            alpha *= albedoTex[p][3];
        }
        if (kMasked && alpha < k[7]) q.kill |= static_cast<uint8_t>(1u << p);

        float n[3] = {q.varyings[1][0][p], q.varyings[1][1][p], q.varyings[1][2][p]};
        float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (len > 0) n[0] /= len, n[1] /= len, n[2] /= len;
        if (hasNormal) {
            // Tangent space: T orthogonalised against N, B = sign · N × T.
            float t[3] = {q.varyings[2][0][p], q.varyings[2][1][p], q.varyings[2][2][p]};
            const float d = dot3(t, n);
            for (int i = 0; i < 3; ++i) t[i] -= n[i] * d;
            const float tl = std::sqrt(dot3(t, t));
            if (tl > 1e-6f) {
                for (float& v : t) v /= tl;
                const float s = q.varyings[2][3][p];
                const float b[3] = {s * (n[1] * t[2] - n[2] * t[1]), s * (n[2] * t[0] - n[0] * t[2]), s * (n[0] * t[1] - n[1] * t[0])};
                const float tx = (normalTex[p][0] * 2.0f - 1.0f) * k[15], ty = (normalTex[p][1] * 2.0f - 1.0f) * k[15];
                const float tz = normalTex[p][2] * 2.0f - 1.0f;
                float m[3];
                for (int i = 0; i < 3; ++i) m[i] = t[i] * tx + b[i] * ty + n[i] * tz;
                len = std::sqrt(dot3(m, m));
                if (len > 0) n[0] = m[0] / len, n[1] = m[1] / len, n[2] = m[2] / len;
            }
        }
        if (!q.frontFacing) n[0] = -n[0], n[1] = -n[1], n[2] = -n[2];

        // RT0: indirect (baked irradiance E: radiance albedo·E/π) + ambient + emissive.
        float accum[3];
        for (int i = 0; i < 3; ++i)
            accum[i] = albedo[i] * (q.varyings[5][i][p] * (1.0f / 3.14159265f) + k[12 + i]) + k[4 + i];
        const float lum = 0.2126f * accum[0] + 0.7152f * accum[1] + 0.0722f * accum[2];
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = accum[i] * (1.0f / kAccumScale);
        q.color[0][3][p] = lum * (1.0f / kAccumScale);

        // RT1: FP16 X and Y of the view-space normal, byte by byte.
        const uint16_t hx = cf::floatToHalf(n[0]), hy = cf::floatToHalf(n[1]);
        q.color[1][0][p] = byteOf(hx >> 8u);
        q.color[1][1][p] = byteOf(hx & 0xFFu);
        q.color[1][2][p] = byteOf(hy >> 8u);
        q.color[1][3][p] = byteOf(hy & 0xFFu);

        // RT2: motion in pixels (this frame's window position minus the previous frame's).
        const float cw = q.varyings[3][2][p], pw = q.varyings[4][2][p];
        float mx = 0.0f, my = 0.0f;
        if (cw > 0.0f && pw > 0.0f) {
            mx = (q.varyings[3][0][p] / cw - q.varyings[4][0][p] / pw) * k[16];
            my = -(q.varyings[3][1][p] / cw - q.varyings[4][1][p] / pw) * k[17];
        }
        q.color[2][0][p] = saturate((128.0f + std::nearbyint(mx * kMotionStepsPerPixel)) * (1.0f / 255.0f));
        q.color[2][1][p] = saturate((128.0f + std::nearbyint(my * kMotionStepsPerPixel)) * (1.0f / 255.0f));
        q.color[2][2][p] = k[8];  // already encoded: log2(power) / 11
        q.color[2][3][p] = k[9];

        // RT3: albedo (gamma 2) and the baked sun occlusion.
        for (int i = 0; i < 3; ++i) q.color[3][i][p] = std::sqrt(saturate(albedo[i]));
        q.color[3][3][p] = saturate(q.varyings[5][3][p]);
    }
}

// Pixels no geometry covered: sky radiance in RT0, no normal, no motion, sun occlusion 0 (the
// notes: the sky "writes 0 to the sunlight occlusion channel", so the sun pass skips it).
void fpSky(FragmentQuad& q) {
    const float* k = q.constants;  // 0: sky radiance rgb
    for (int p = 0; p < 4; ++p) {
        const float lum = 0.2126f * k[0] + 0.7152f * k[1] + 0.0722f * k[2];
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = k[i] * (1.0f / kAccumScale);
        q.color[0][3][p] = lum * (1.0f / kAccumScale);
        for (int i = 0; i < 4; ++i) q.color[1][i][p] = 0.0f;
        q.color[2][0][p] = q.color[2][1][p] = 128.0f / 255.0f;
        q.color[2][2][p] = q.color[2][3][p] = 0.0f;
        for (int i = 0; i < 4; ++i) q.color[3][i][p] = 0.0f;
    }
}

// RT0's samples of each pixel into linear radiance (kFpResolve).
void fpResolve(FragmentQuad& q) {
    const float* k = q.constants;
    float sum[4][4] = {};
    if (k[4] > 0.5f) {
        gpu::quadSample(q, 0, q.varyings[0][0], q.varyings[0][1], sum);
    } else {
        const int sx = static_cast<int>(k[0]), sy = static_cast<int>(k[1]);
        for (int j = 0; j < sy; ++j)
            for (int i = 0; i < sx; ++i) {
                float u[4], v[4], texel[4][4];
                for (int p = 0; p < 4; ++p) {
                    u[p] = q.varyings[0][0][p] + (static_cast<float>(i) + 0.5f - 0.5f * k[0]) * k[2];
                    v[p] = q.varyings[0][1][p] + (static_cast<float>(j) + 0.5f - 0.5f * k[1]) * k[3];
                }
                gpu::quadSample(q, 0, u, v, texel);
                for (int p = 0; p < 4; ++p)
                    for (int c = 0; c < 3; ++c) sum[p][c] += texel[p][c];
            }
        const float inv = 1.0f / static_cast<float>(sx * sy);
        for (int p = 0; p < 4; ++p)
            for (int c = 0; c < 3; ++c) sum[p][c] *= inv;
    }
    for (int p = 0; p < 4; ++p) {
        for (int c = 0; c < 3; ++c) q.color[0][c][p] = sum[p][c] * kAccumScale;
        q.color[0][3][p] = 1.0f;
    }
}

inline float linearToSrgb(float c) { return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f; }
inline float srgbDecode(float c) { return c <= 0.04045f ? c * (1.0f / 12.92f) : std::pow((c + 0.055f) * (1.0f / 1.055f), 2.4f); }
// The value an FP16 target stores for `v` (the RSX's PK2H/UP2H pair in a real program).
inline float roundToHalf(float v) { return cf::halfToFloat(cf::floatToHalf(v)); }

// The tone map (kFpToneMap): the seed's photographic operator. Exposure scales the pixel so the
// adapted log-average maps to the key (L = a / L̄ · L_w; or the fixed exposure), then Reinhard's
// extended curve L_d = L (1 + L / L_white²) / (1 + L) compresses it (L = L_white maps to 1); the
// colour keeps its ratios (scaled by L_d / L), is clamped and sRGB-encoded.
void fpToneMap(FragmentQuad& q) {
    const float* k = q.constants;
    float texel[4][4];
    gpu::quadSample(q, 0, q.varyings[0][0], q.varyings[0][1], texel);
    float scale = k[2];
    if (k[0] > 0.5f) {
        float adapted[4][4];
        const float centre[4] = {0.5f, 0.5f, 0.5f, 0.5f};
        gpu::quadSample(q, 1, centre, centre, adapted);
        scale = k[1] / std::max(adapted[0][0], 1e-6f);
    }
    for (int p = 0; p < 4; ++p) {
        const float c[3] = {std::max(texel[p][0], 0.0f) * scale, std::max(texel[p][1], 0.0f) * scale, std::max(texel[p][2], 0.0f) * scale};
        const float L = k[4] * c[0] + k[5] * c[1] + k[6] * c[2];
        const float ratio = L > 0.0f ? (1.0f + L * k[3]) / (1.0f + L) : 1.0f;  // L_d / L
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = linearToSrgb(saturate(c[i] * ratio));
        q.color[0][3][p] = 1.0f;
    }
}

// The log-luminance chain's first level (kFpLogLuminance): per output texel, the mean of
// log(δ + L) over its 4 × 4 pixels of the HDR image, those inside the image only.
void fpLogLuminance(FragmentQuad& q) {
    const float* k = q.constants;
    float sum[4] = {}, count[4] = {};
    float bx[4], by[4];
    for (int p = 0; p < 4; ++p) bx[p] = std::floor(q.x[p]) * 4.0f, by[p] = std::floor(q.y[p]) * 4.0f;
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
            float u[4], v[4], texel[4][4];
            bool inside[4];
            for (int p = 0; p < 4; ++p) {
                const float x = bx[p] + static_cast<float>(i), y = by[p] + static_cast<float>(j);
                inside[p] = x < k[2] && y < k[3];
                u[p] = (std::min(x, k[2] - 1.0f) + 0.5f) * k[0];
                v[p] = (std::min(y, k[3] - 1.0f) + 0.5f) * k[1];
            }
            gpu::quadSample(q, 0, u, v, texel);
            for (int p = 0; p < 4; ++p) {
                if (!inside[p]) continue;
                const float L = std::max(k[4] * texel[p][0] + k[5] * texel[p][1] + k[6] * texel[p][2], 0.0f);
                sum[p] += std::log(k[7] + L);
                count[p] += 1.0f;
            }
        }
    for (int p = 0; p < 4; ++p) {
        const float mean = count[p] > 0.0f ? sum[p] / count[p] : 0.0f;
        const float hi = roundToHalf(mean);
        q.color[0][0][p] = hi;
        q.color[0][1][p] = mean - hi;
        q.color[0][2][p] = 0.0f;
        q.color[0][3][p] = 1.0f;
    }
}

// A 4 × 4 reduction of the chain (kFpLuminanceReduce), each source texel weighted by the image
// pixels it covers: the weighted mean of means is the mean over those pixels.
void fpLuminanceReduce(FragmentQuad& q) {
    const float* k = q.constants;
    const float span = k[4], W = k[5], H = k[6];
    auto cover = [span](float i, float size) { return std::max(std::min((i + 1.0f) * span, size) - i * span, 0.0f); };
    float sum[4] = {}, weight[4] = {};
    float bx[4], by[4];
    for (int p = 0; p < 4; ++p) bx[p] = std::floor(q.x[p]) * 4.0f, by[p] = std::floor(q.y[p]) * 4.0f;
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
            float u[4], v[4], w[4], texel[4][4];
            for (int p = 0; p < 4; ++p) {
                const float x = bx[p] + static_cast<float>(i), y = by[p] + static_cast<float>(j);
                w[p] = x < k[2] && y < k[3] ? cover(x, W) * cover(y, H) : 0.0f;
                u[p] = (std::min(x, k[2] - 1.0f) + 0.5f) * k[0];
                v[p] = (std::min(y, k[3] - 1.0f) + 0.5f) * k[1];
            }
            gpu::quadSample(q, 0, u, v, texel);
            for (int p = 0; p < 4; ++p)
                if (w[p] > 0.0f) sum[p] += w[p] * (texel[p][0] + texel[p][1]), weight[p] += w[p];
        }
    for (int p = 0; p < 4; ++p) {
        const float mean = weight[p] > 0.0f ? sum[p] / weight[p] : 0.0f;
        const float hi = roundToHalf(mean);
        q.color[0][0][p] = hi;
        q.color[0][1][p] = mean - hi;
        q.color[0][2][p] = 0.0f;
        q.color[0][3][p] = 1.0f;
    }
}

// The adaptation (kFpAdapt): this frame's log-average, exp(mean log(δ + L)), with the blend
// weight in alpha for the ROP (the seed's Lum_n = Lum_{n−1} + (Lum − Lum_{n−1})(1 − e^{−τ})).
void fpAdapt(FragmentQuad& q) {
    float texel[4][4];
    const float centre[4] = {0.5f, 0.5f, 0.5f, 0.5f};
    gpu::quadSample(q, 0, centre, centre, texel);
    const float average = std::exp(texel[0][0] + texel[0][1]);
    for (int p = 0; p < 4; ++p) {
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = average;
        q.color[0][3][p] = q.constants[0];
    }
}

// Colour grading (kFpGrade): the LUT's trilinear lookup of the LDR colour (sRGB-encoded values,
// as .cube files for display-referred grading expect).
void fpGrade(FragmentQuad& q) {
    const float* k = q.constants;
    const float N = k[0];
    float texel[4][4];
    gpu::quadSample(q, 0, q.varyings[0][0], q.varyings[0][1], texel);
    float u0[4], u1[4], v[4], f[4];
    for (int p = 0; p < 4; ++p) {
        float idx[3];
        for (int i = 0; i < 3; ++i) idx[i] = saturate((texel[p][i] - k[4 + i]) * k[8 + i]) * (N - 1.0f);
        const float b0 = std::min(std::floor(idx[2]), N - 1.0f), b1 = std::min(b0 + 1.0f, N - 1.0f);
        f[p] = idx[2] - b0;
        u0[p] = (b0 * N + 0.5f + idx[0]) * k[1];
        u1[p] = (b1 * N + 0.5f + idx[0]) * k[1];
        v[p] = (idx[1] + 0.5f) * k[2];
    }
    float s0[4][4], s1[4][4];
    gpu::quadSample(q, 1, u0, v, s0);
    gpu::quadSample(q, 1, u1, v, s1);
    for (int p = 0; p < 4; ++p) {
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = saturate(s0[p][i] + (s1[p][i] - s0[p][i]) * f[p]);
        q.color[0][3][p] = 1.0f;
    }
}

// The vignette (kFpVignette): 1 − strength · smoothstep(inner, 1, r), r the distance from the
// centre over the half diagonal, applied in linear light; pixels inside the inner radius are
// passed through untouched.
void fpVignette(FragmentQuad& q) {
    const float* k = q.constants;
    float texel[4][4];
    gpu::quadSample(q, 0, q.varyings[0][0], q.varyings[0][1], texel);
    for (int p = 0; p < 4; ++p) {
        const float dx = q.x[p] - k[1], dy = q.y[p] - k[2];
        const float r = std::sqrt(dx * dx + dy * dy) * k[3];
        float t = saturate((r - k[4]) / (1.0f - k[4]));
        t = t * t * (3.0f - 2.0f * t);
        const float factor = 1.0f - k[0] * t;
        for (int i = 0; i < 3; ++i)
            q.color[0][i][p] = factor >= 1.0f ? texel[p][i] : linearToSrgb(saturate(srgbDecode(texel[p][i]) * factor));
        q.color[0][3][p] = 1.0f;
    }
}

// The transparent object's coverage at each pixel (constants 0, 1; unit 0 = its albedo texture).
inline void transparentAlbedo(FragmentQuad& q, float albedo[4][4]) {
    const float* k = q.constants;
    float tex[4][4];
    const bool hasAlbedo = k[7] > 0.5f;
    if (hasAlbedo) gpu::quadSample(q, 0, q.varyings[0][0], q.varyings[0][1], tex);
    for (int p = 0; p < 4; ++p) {
        for (int i = 0; i < 3; ++i) albedo[p][i] = k[i] * (hasAlbedo ? srgbToLinear(tex[p][i]) : 1.0f);
        albedo[p][3] = saturate(k[3] * (hasAlbedo ? tex[p][3] : 1.0f));
    }
}

// The cover draw: RT0 × (1 − coverage), under blend ZERO, ONE_MINUS_SRC_ALPHA on all four
// channels (rgb and the luminance in a alike).
void fpTransparentCover(FragmentQuad& q) {
    float albedo[4][4];
    transparentAlbedo(q, albedo);
    for (int p = 0; p < 4; ++p) {
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = 0.0f;
        q.color[0][3][p] = albedo[p][3];
    }
}

// Film grain (kFpGrain): grain::apply on the texel's bytes, the SPU jobs' maths. A8R8G8B8 texels
// arrive as byte / 255 and the ROP stores trunc(f · 255 + 0.5), so the bytes pass through exactly.
void fpGrain(FragmentQuad& q) {
    const float* k = q.constants;
    const uint32_t key = static_cast<uint32_t>(k[0]) | static_cast<uint32_t>(k[1]) << 16;
    const uint32_t strength = static_cast<uint32_t>(k[2]);
    float u[4], v[4], texel[4][4];
    for (int p = 0; p < 4; ++p) u[p] = q.x[p] * k[4], v[p] = q.y[p] * k[5];
    gpu::quadSample(q, 0, u, v, texel);
    auto byte = [](float f) { return static_cast<uint32_t>(saturate(f) * 255.0f + 0.5f); };
    for (int p = 0; p < 4; ++p) {
        const uint32_t argb = byte(texel[p][3]) << 24 | byte(texel[p][0]) << 16 | byte(texel[p][1]) << 8 | byte(texel[p][2]);
        const uint32_t out = grain::apply(argb, key, strength, static_cast<uint32_t>(q.x[p]), static_cast<uint32_t>(q.y[p]));
        constexpr float kInv = 1.0f / 255.0f;
        q.color[0][0][p] = static_cast<float>((out >> 16) & 0xFFu) * kInv;
        q.color[0][1][p] = static_cast<float>((out >> 8) & 0xFFu) * kInv;
        q.color[0][2][p] = static_cast<float>(out & 0xFFu) * kInv;
        q.color[0][3][p] = static_cast<float>(out >> 24) * kInv;
    }
}

void vpLightVolume(const VertexIn& in, const float* c, VertexOut& out) {
    const float p[4] = {in.attr[0][0], in.attr[0][1], in.attr[0][2], 1.0f};
    for (int i = 0; i < 4; ++i) out.position[i] = dot4(constant(c, static_cast<uint32_t>(i)), p);
}

inline float smoothstep(float e0, float e1, float x) {
    const float t = saturate((x - e0) / std::max(e1 - e0, 1e-6f));
    return t * t * (3.0f - 2.0f * t);
}

// Blinn-Phong's normalised specular term at view-space position P (V = −P / |P|) from RT2's
// encoded power and intensity.
inline float blinnPhong(const float N[3], const float L[3], const float P[3], float powerCode, float intensity) {
    if (intensity <= 0.0f) return 0.0f;
    const float plen = std::sqrt(dot3(P, P));
    if (plen <= 0.0f) return 0.0f;
    const float V[3] = {-P[0] / plen, -P[1] / plen, -P[2] / plen};
    const float Hv[3] = {L[0] + V[0], L[1] + V[1], L[2] + V[2]};
    const float hl = std::sqrt(dot3(Hv, Hv));
    const float ndoth = hl > 0 ? std::max(0.0f, dot3(N, Hv) / hl) : 0.0f;
    if (ndoth <= 0.0f) return 0.0f;
    const float power = std::exp2(powerCode * kSpecPowerLog2Range);
    return intensity * (power + 8.0f) * (1.0f / 8.0f) * std::exp2(power * std::log2(ndoth));
}

// The lit draw, added to RT0 (blend ONE, ONE) after the cover: the object's light premultiplied by
// its coverage — coverage × albedo × (indirect + ambient + the uber-lights' diffuse) + coverage ×
// emissive — plus the uber-lights' specular, which is not thinned by the coverage (a reflection on
// clear glass is as bright as on a mirror of the same spec terms). a = the added luminance, so
// RT0's a stays the luminance of its rgb. Two-sided surfaces light their back faces with the
// flipped normal. No shadows; the sun is scaled by the object's baked sun visibility.
void fpTransparent(FragmentQuad& q) {
    const float* k = q.constants;
    float albedo[4][4];
    transparentAlbedo(q, albedo);
    const uint32_t lights = std::min(static_cast<uint32_t>(k[11]), kMaxUberLights);
    for (int p = 0; p < 4; ++p) {
        float N[3] = {q.varyings[1][0][p], q.varyings[1][1][p], q.varyings[1][2][p]};
        const float len = std::sqrt(dot3(N, N));
        if (len > 0) N[0] /= len, N[1] /= len, N[2] /= len;
        if (!q.frontFacing) N[0] = -N[0], N[1] = -N[1], N[2] = -N[2];
        const float P[3] = {q.varyings[2][0][p], q.varyings[2][1][p], q.varyings[2][2][p]};
        const float sunVisibility = saturate(q.varyings[3][3][p]);
        float diffuse[3], spec[3] = {0.0f, 0.0f, 0.0f};
        for (int i = 0; i < 3; ++i) diffuse[i] = q.varyings[3][i][p] * (1.0f / 3.14159265f) + k[8 + i];
        for (uint32_t l = 0; l < lights; ++l) {
            const float* u = k + 16 + 12 * l;
            const float range = u[3];
            float L[3], atten = 1.0f;
            if (range <= 0.0f) {  // the sun
                for (int i = 0; i < 3; ++i) L[i] = u[i];
                atten = sunVisibility;
            } else {
                for (int i = 0; i < 3; ++i) L[i] = u[i] - P[i];
                const float dist = std::sqrt(dot3(L, L));
                if (dist >= range || dist <= 0.0f) continue;
                for (float& c : L) c /= dist;
                const float f = 1.0f - (dist * dist) / (range * range);
                const float cone = -(L[0] * u[8] + L[1] * u[9] + L[2] * u[10]);
                atten = f * f * smoothstep(u[11], u[7], cone);
            }
            if (atten <= 0.0f) continue;
            const float ndotl = dot3(N, L);
            if (ndotl <= 0.0f) continue;
            const float s = blinnPhong(N, L, P, k[12], k[13]);
            for (int i = 0; i < 3; ++i) {
                diffuse[i] += u[4 + i] * atten * ndotl;
                spec[i] += u[4 + i] * atten * ndotl * s;
            }
        }
        const float cover = albedo[p][3];
        float c[3];
        for (int i = 0; i < 3; ++i) c[i] = cover * (albedo[p][i] * diffuse[i] + k[4 + i]) + spec[i];
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = c[i] * (1.0f / kAccumScale);
        q.color[0][3][p] = (0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]) * (1.0f / kAccumScale);
    }
}

// The Poisson disk of the shadow filter (unit disk, sorted by angle: taken every n-th, each of n
// samples gets taps spread around the circle).
constexpr float kPoisson[kPcfTaps][2] = {{-0.7094f, -0.1199f}, {-0.1990f, -0.1623f}, {-0.2308f, -0.9390f}, {0.3328f, -0.7148f},
                                         {0.5413f, -0.3164f},  {0.8680f, 0.3782f},   {0.3812f, 0.2029f},   {0.4971f, 0.8241f},
                                         {-0.0475f, 0.9175f},  {-0.0509f, 0.3149f},  {-0.4519f, 0.6207f},  {-0.8508f, 0.3739f}};

// PCF over taps first, first + step, … of a Poisson set, each a hardware 2×2 compare on `unit`:
// adds each tap's passing fraction to lit[p]; returns the number of taps taken.
inline float pcfTaps(FragmentQuad& q, uint32_t unit, const float (*set)[2], uint32_t count, uint32_t first, uint32_t step,
                     const float su[4], const float sv[4], const float ref[4], float radius, float lit[4]) {
    float n = 0.0f;
    for (uint32_t t = first; t < count; t += step) {
        float tu[4], tv[4], r[4];
        for (int p = 0; p < 4; ++p) tu[p] = su[p] + set[t][0] * radius, tv[p] = sv[p] + set[t][1] * radius;
        gpu::quadCompare(q, unit, tu, tv, ref, r);
        for (int p = 0; p < 4; ++p) lit[p] += r[p];
        n += 1.0f;
    }
    return n;
}

// Sample s's texel centre in the super-sampled G-buffer (sx × sy samples per pixel), per pixel.
inline void sampleCoords(const FragmentQuad& q, uint32_t s, uint32_t sx, uint32_t sy, float texW, float texH, float u[4], float v[4]) {
    for (int p = 0; p < 4; ++p) {
        const float tx = std::floor(q.x[p]) * static_cast<float>(sx) + static_cast<float>(s % sx);
        const float ty = std::floor(q.y[p]) * static_cast<float>(sy) + static_cast<float>(s / sx);
        u[p] = (tx + 0.5f) / texW;
        v[p] = (ty + 0.5f) / texH;
    }
}

// The view-space positions of a quad's pixels from their window positions and the stored depth
// (`invProj`: the inverse projection's rows); valid: not the sky (depth 1), nothing to light there.
inline void viewPositions(const FragmentQuad& q, const float* invProj, float W, float H, const float depth[4][4], float P[4][3],
                          bool valid[4]) {
    for (int p = 0; p < 4; ++p) {
        const float d = depth[p][0];
        const float ndc[4] = {2.0f * q.x[p] / W - 1.0f, 1.0f - 2.0f * q.y[p] / H, 2.0f * d - 1.0f, 1.0f};
        float h[4];
        for (int i = 0; i < 4; ++i) h[i] = dot4(invProj + 4 * i, ndc);
        valid[p] = d < 1.0f && h[3] != 0.0f;
        for (int i = 0; i < 3; ++i) P[p][i] = valid[p] ? h[i] / h[3] : 0.0f;
    }
}

// The G-buffer's material layers at a sample's coordinates: RT1 (normal), RT2 (motion,
// specular), RT3 (albedo, sun occlusion) on units 1–3.
inline void sampleMaterial(FragmentQuad& q, const float u[4], const float v[4], float rt1[4][4], float rt2[4][4], float rt3[4][4]) {
    gpu::quadSample(q, 1, u, v, rt1);
    gpu::quadSample(q, 2, u, v, rt2);
    gpu::quadSample(q, 3, u, v, rt3);
}

// A view-space position through a shadow map's clip rows (constants 9–12 of the light and sun
// programs, `rows` = k + 36).
inline void shadowClip(const float* rows, const float P[3], float c[4]) {
    const float pv[4] = {P[0], P[1], P[2], 1.0f};
    for (int i = 0; i < 4; ++i) c[i] = dot4(rows + 4 * i, pv);
}

// RT1's view-space normal: X and Y as FP16 split into bytes, Z reconstructed (facing the viewer).
inline void decodeNormal(const float rt1[4], float N[3]) {
    const auto byte = [](float c) { return static_cast<uint32_t>(c * 255.0f + 0.5f); };
    const uint16_t hx = static_cast<uint16_t>(byte(rt1[0]) << 8 | byte(rt1[1]));
    const uint16_t hy = static_cast<uint16_t>(byte(rt1[2]) << 8 | byte(rt1[3]));
    N[0] = cf::halfToFloat(hx);
    N[1] = cf::halfToFloat(hy);
    N[2] = std::sqrt(std::max(0.0f, 1.0f - N[0] * N[0] - N[1] * N[1]));
}

// A deferred light as Killzone 2 ran it under MSAA: once per pixel, lighting every sample of the
// pixel from the G-buffer and writing the average. Every sample uses the pixel's centre for its
// screen position (the notes' "same screen position coordinates for all samples"), its own depth,
// normal and material. Blinn-Phong with a smooth distance falloff to 0 at the range. Shadowed
// variants filter the light's shadow map with up to 12 Poisson taps, each a hardware 2×2 PCF
// compare, the set distributed across the pixel's samples (sample s takes taps s, s + n, …).
template <uint32_t kType, bool kShadowed>
void fpLight(FragmentQuad& q) {
    const float* k = q.constants;
    const float lightPos[3] = {k[0], k[1], k[2]};
    const float range = k[3];
    const float axis[3] = {k[8], k[9], k[10]};
    const float cosOuter = k[11], cosInner = k[12];
    const float W = k[32], H = k[33];
    const uint32_t sx = static_cast<uint32_t>(k[34]), sy = static_cast<uint32_t>(k[35]);
    const uint32_t samples = sx * sy;
    const float texW = W * static_cast<float>(sx), texH = H * static_cast<float>(sy);
    const bool spotLike = kType != kFpLightPoint;
    float sum[4][3] = {};
    for (uint32_t s = 0; s < samples; ++s) {
        float u[4], v[4];
        sampleCoords(q, s, sx, sy, texW, texH, u, v);
        float depth[4][4], rt1[4][4], rt2[4][4], rt3[4][4];
        gpu::quadSample(q, 0, u, v, depth);
        float P[4][3];
        bool valid[4];
        bool any = false;
        viewPositions(q, k + 16, W, H, depth, P, valid);
        for (int p = 0; p < 4; ++p) {
            if (valid[p]) {
                const float dx = lightPos[0] - P[p][0], dy = lightPos[1] - P[p][1], dz = lightPos[2] - P[p][2];
                valid[p] = dx * dx + dy * dy + dz * dz < range * range;  // beyond the range: no light
            }
            any |= valid[p];
        }
        // A dynamic branch the RSX's shaders also take: out of range everywhere, read nothing else.
        if (!any) continue;
        sampleMaterial(q, u, v, rt1, rt2, rt3);
        float shadow[4] = {1.0f, 1.0f, 1.0f, 1.0f};
        if constexpr (kShadowed) {
            const float strength = k[52], bias = k[53], radius = k[54];
            const bool allTaps = k[55] > 0.5f;
            float su[4], sv[4], ref[4];
            bool inMap[4];
            for (int p = 0; p < 4; ++p) {
                float c[4];
                shadowClip(k + 36, P[p], c);
                inMap[p] = valid[p] && c[3] > 0.0f;
                const float iw = inMap[p] ? 1.0f / c[3] : 0.0f;
                su[p] = c[0] * iw * 0.5f + 0.5f;
                sv[p] = 0.5f - c[1] * iw * 0.5f;
                ref[p] = std::clamp(c[2] * iw * 0.5f + 0.5f - bias, 0.0f, 1.0f);
            }
            const uint32_t first = allTaps ? 0 : s, step = allTaps ? 1 : samples;
            float lit[4] = {};
            const float taps = pcfTaps(q, 4, kPoisson, kPcfTaps, first, step, su, sv, ref, radius, lit);
            for (int p = 0; p < 4; ++p)
                if (inMap[p] && taps > 0) shadow[p] = 1.0f - strength * (1.0f - lit[p] / taps);
        }
        for (int p = 0; p < 4; ++p) {
            if (!valid[p]) continue;
            float L[3] = {lightPos[0] - P[p][0], lightPos[1] - P[p][1], lightPos[2] - P[p][2]};
            const float dist = std::sqrt(dot3(L, L));
            if (dist >= range || dist <= 0.0f) continue;
            for (float& c : L) c /= dist;
            const float f = 1.0f - (dist * dist) / (range * range);
            float atten = f * f;
            if (spotLike) {
                const float cone = -(L[0] * axis[0] + L[1] * axis[1] + L[2] * axis[2]);
                const float spot = smoothstep(cosOuter, cosInner, cone);
                // A spot lights its cone (shadowed). A Frankenstein light is a point light outside
                // its cone and a shadowed spot inside it: this is its point part, 1 − the spot's
                // profile (its spot part is drawn with the spot programs).
                atten *= kType == kFpLightSpot ? spot * shadow[p] : 1.0f - spot;
            }
            if (atten <= 0.0f) continue;
            // The G-buffer: FP16 normal X, Y (Z reconstructed), spec terms, albedo (gamma 2).
            float N[3];
            decodeNormal(rt1[p], N);
            const float ndotl = dot3(N, L);
            if (ndotl <= 0.0f) continue;
            const float spec = blinnPhong(N, L, P[p], rt2[p][2], rt2[p][3]);
            const float scale = atten * ndotl;
            for (int i = 0; i < 3; ++i) {
                const float albedo = rt3[p][i] * rt3[p][i];
                sum[p][i] += k[4 + i] * scale * (albedo + spec);
            }
        }
    }
    const float inv = 1.0f / static_cast<float>(samples);
    for (int p = 0; p < 4; ++p) {
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = sum[p][i] * inv * (1.0f / kAccumScale);
        q.color[0][3][p] = (0.2126f * sum[p][0] + 0.7152f * sum[p][1] + 0.0722f * sum[p][2]) * inv * (1.0f / kAccumScale);
    }
}

// A sun cascade's shadow map: object → world, then light space, then whole texels from the
// snapped origin (the subtraction before the scale, so a whole-texel move of the origin moves
// every window position by exactly that many texels), then clip. Orthographic: w = 1.
void vpSunShadow(const VertexIn& in, const float* c, VertexOut& out) {
    const float p[4] = {in.attr[0][0], in.attr[0][1], in.attr[0][2], 1.0f};
    const float w[4] = {dot4(constant(c, 0), p), dot4(constant(c, 1), p), dot4(constant(c, 2), p), 1.0f};
    const float* scale = constant(c, 6);
    for (int i = 0; i < 2; ++i) {
        const float texels = (dot3(constant(c, 3 + static_cast<uint32_t>(i)), w) + constant(c, 3 + static_cast<uint32_t>(i))[3]) * scale[0];
        out.position[i] = texels * scale[1] - 1.0f;
    }
    out.position[2] = (dot3(constant(c, 5), w) + constant(c, 5)[3]) * scale[2];
    out.position[3] = 1.0f;
}

// The Poisson sets of the sun's PCF, one per tap count (unit disk, sorted by angle, centroid near
// 0: every n-th tap of a set is still spread around the disk).
constexpr float kSunPoisson8[8][2] = {{-0.7021f, -0.1956f}, {-0.1032f, -0.3497f}, {0.0909f, -0.7583f}, {0.4690f, -0.3742f},
                                      {0.5344f, 0.2194f},   {0.0165f, 0.2648f},   {0.0396f, 0.9168f},  {-0.5043f, 0.3159f}};
constexpr float kSunPoisson4[4][2] = {{-0.3000f, -0.6500f}, {0.6500f, -0.3000f}, {0.3000f, 0.6500f}, {-0.6500f, 0.3000f}};

// The sun-occlusion mask: a pixel lives (and the stencil marks it) when any of its samples has a
// baked sun occlusion above 0. The sky and surfaces facing away from the sun have 0.
void fpSunMask(FragmentQuad& q) {
    const float* k = q.constants;
    const float W = k[0], H = k[1];
    const uint32_t sx = static_cast<uint32_t>(k[2]), sy = static_cast<uint32_t>(k[3]);
    const float texW = W * static_cast<float>(sx), texH = H * static_cast<float>(sy);
    bool lit[4] = {};
    for (uint32_t s = 0; s < sx * sy; ++s) {
        float u[4], v[4], rt3[4][4];
        sampleCoords(q, s, sx, sy, texW, texH, u, v);
        gpu::quadSample(q, 3, u, v, rt3);
        for (int p = 0; p < 4; ++p) lit[p] |= rt3[p][3] > 0.5f / 255.0f;
    }
    for (int p = 0; p < 4; ++p) {
        if (!lit[p]) q.kill |= static_cast<uint8_t>(1u << p);
        for (int i = 0; i < 4; ++i) q.color[0][i][p] = 0.0f;
    }
}

// The sun, one cascade: once per pixel, as the lights (their MSAA rule: the pixel's centre for
// every sample's screen position, each sample's own depth, normal and material, the average
// written). Per sample: the real-time shadow (the cascade's PCF, its taps split among the samples)
// and the baked sun occlusion (RT3.a); the sun's visibility is their minimum. Full: each sample
// its own lighting equation. Reduced: one equation for the closest sample with the samples'
// averaged albedo, scaled by each sample's visibility.
template <bool kReduced>
void fpSun(FragmentQuad& q) {
    const float* k = q.constants;
    const float L[3] = {k[0], k[1], k[2]};
    const bool shadowed = k[8] > 0.5f, allTaps = k[10] > 0.5f;
    const uint32_t tapCount = static_cast<uint32_t>(k[9]);
    const float W = k[32], H = k[33];
    const uint32_t sx = static_cast<uint32_t>(k[34]), sy = static_cast<uint32_t>(k[35]);
    const uint32_t samples = sx * sy;
    const float bias = k[52], radius = k[53];
    // The cascade's range on the stored 24-bit depth, as the depth bounds test compares it.
    constexpr float kDepthMax = 16777215.0f;
    const long dbMin = std::lround(k[12] * kDepthMax), dbMax = std::lround(k[13] * kDepthMax);
    const float texW = W * static_cast<float>(sx), texH = H * static_cast<float>(sy);
    const float (*set)[2] = tapCount >= 12 ? kPoisson : tapCount >= 8 ? kSunPoisson8 : kSunPoisson4;
    const uint32_t taps = tapCount >= 12 ? 12u : tapCount >= 8 ? 8u : 4u;
    float sum[4][3] = {};
    // Reduced: the closest sample's equation, the averaged albedo and visibility.
    float closest[4], albedoSum[4][3] = {}, visSum[4] = {}, eqN[4][3] = {}, eqP[4][3] = {}, eqSpec[4][2] = {};
    uint32_t ownSamples[4] = {};  // this cascade's samples of the pixel: the albedo's average
    float sample0[4] = {};        // sample 0's visibility when it is this cascade's (the sun.shadow layer)
    for (float& c : closest) c = 2.0f;
    for (uint32_t s = 0; s < samples; ++s) {
        float u[4], v[4];
        sampleCoords(q, s, sx, sy, texW, texH, u, v);
        float depth[4][4], rt1[4][4], rt2[4][4], rt3[4][4];
        gpu::quadSample(q, 0, u, v, depth);
        float P[4][3];
        bool valid[4], any = false;
        viewPositions(q, k + 16, W, H, depth, P, valid);
        for (int p = 0; p < 4; ++p) {
            const long zi = std::lround(depth[p][0] * kDepthMax);
            valid[p] = valid[p] && zi >= dbMin && zi <= dbMax;  // this cascade's samples only
            any |= valid[p];
        }
        if (!any) continue;
        sampleMaterial(q, u, v, rt1, rt2, rt3);
        float shadow[4] = {1.0f, 1.0f, 1.0f, 1.0f};
        if (shadowed) {
            float su[4], sv[4], ref[4];
            bool inMap[4];
            for (int p = 0; p < 4; ++p) {
                float c[4];
                shadowClip(k + 36, P[p], c);
                su[p] = c[0] * 0.5f + 0.5f;
                sv[p] = 0.5f - c[1] * 0.5f;
                ref[p] = std::clamp(c[2] - bias, 0.0f, 1.0f);
                inMap[p] = valid[p] && su[p] >= 0.0f && su[p] <= 1.0f && sv[p] >= 0.0f && sv[p] <= 1.0f;
            }
            const uint32_t first = allTaps ? 0 : s % taps, step = allTaps ? 1 : std::max(1u, std::min(samples, taps));
            float lit[4] = {};
            const float n = pcfTaps(q, 4, set, taps, first, step, su, sv, ref, radius, lit);
            for (int p = 0; p < 4; ++p)
                if (inMap[p] && n > 0) shadow[p] = lit[p] / n;
        }
        for (int p = 0; p < 4; ++p) {
            if (!valid[p]) continue;
            const float visibility = std::min(shadow[p], rt3[p][3]);
            if (s == 0) sample0[p] = visibility;
            float N[3];
            decodeNormal(rt1[p], N);
            if constexpr (kReduced) {
                for (int i = 0; i < 3; ++i) albedoSum[p][i] += rt3[p][i] * rt3[p][i];
                visSum[p] += visibility;
                ++ownSamples[p];
                if (depth[p][0] < closest[p]) {
                    closest[p] = depth[p][0];
                    for (int i = 0; i < 3; ++i) eqN[p][i] = N[i], eqP[p][i] = P[p][i];
                    eqSpec[p][0] = rt2[p][2], eqSpec[p][1] = rt2[p][3];
                }
                continue;
            }
            if (visibility <= 0.0f) continue;
            const float ndotl = dot3(N, L);
            if (ndotl <= 0.0f) continue;
            const float spec = blinnPhong(N, L, P[p], rt2[p][2], rt2[p][3]);
            for (int i = 0; i < 3; ++i) sum[p][i] += k[4 + i] * visibility * ndotl * (rt3[p][i] * rt3[p][i] + spec);
        }
    }
    if constexpr (kReduced) {
        for (int p = 0; p < 4; ++p) {
            if (closest[p] > 1.0f) continue;
            const float ndotl = dot3(eqN[p], L);
            if (ndotl <= 0.0f || visSum[p] <= 0.0f) continue;
            const float spec = blinnPhong(eqN[p], L, eqP[p], eqSpec[p][0], eqSpec[p][1]);
            const float own = 1.0f / static_cast<float>(ownSamples[p]);
            // The sum over this cascade's samples of radiance · visibility_s · N·L · (their
            // average albedo + spec): the average below divides by the pixel's sample count.
            for (int i = 0; i < 3; ++i) sum[p][i] = k[4 + i] * visSum[p] * ndotl * (albedoSum[p][i] * own + spec);
        }
    }
    const float inv = 1.0f / static_cast<float>(samples);
    for (int p = 0; p < 4; ++p) {
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = sum[p][i] * inv * (1.0f / kAccumScale);
        q.color[0][3][p] = (0.2126f * sum[p][0] + 0.7152f * sum[p][1] + 0.0722f * sum[p][2]) * inv * (1.0f / kAccumScale);
        for (int i = 0; i < 4; ++i) q.color[1][i][p] = sample0[p];
    }
}

// The forward pass's quads: the corner as the SPU placed it, through constants 0–3.
void vpParticle(const VertexIn& in, const float* c, VertexOut& out) {
    const float p[4] = {in.attr[0][0], in.attr[0][1], in.attr[0][2], 1.0f};
    for (int i = 0; i < 4; ++i) out.position[i] = dot4(constant(c, static_cast<uint32_t>(i)), p);
    for (int i = 0; i < 4; ++i) out.varyings[0][i] = in.attr[1][i];
    out.varyings[1][0] = in.attr[2][0], out.varyings[1][1] = in.attr[2][1], out.varyings[1][2] = in.attr[2][2];
    out.varyings[1][3] = 0.0f;
}

// A soft disc: 1 at the centre, falling smoothly to 0 at the quad's inscribed circle.
inline float discWeight(float u, float v) {
    const float w = saturate(1.0f - (u * u + v * v));
    return w * w;
}

template <bool kAdditive>
void fpParticle(FragmentQuad& q) {
    for (int p = 0; p < 4; ++p) {
        const float w = discWeight(q.varyings[1][0][p], q.varyings[1][1][p]);
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = q.varyings[0][i][p] * w;
        if constexpr (kAdditive)
            q.color[0][3][p] = 0.2126f * q.color[0][0][p] + 0.7152f * q.color[0][1][p] + 0.0722f * q.color[0][2][p];
        else
            q.color[0][3][p] = q.varyings[0][3][p] * w;  // the coverage the blend scales what is behind by
    }
}

// A stored window depth as view depth (m): constants {proj[2][2], proj[3][2], orthographic}.
inline float viewDepthOf(float d, const float* p) {
    if (d >= 1.0f) return kFarViewDepth;
    const float ndc = 2.0f * d - 1.0f;
    if (p[2] > 0.5f) return std::min(kFarViewDepth, -(ndc - p[1]) / p[0]);
    const float den = ndc + p[0];
    return den > 0.0f ? std::min(kFarViewDepth, p[1] / den) : kFarViewDepth;
}

// Half resolution: the soft disc, where the particle is in front of the half-size depth.
template <bool kAdditive>
void fpParticleHalf(FragmentQuad& q) {
    const float* k = q.constants;
    float u[4], v[4], depth[4][4];
    for (int p = 0; p < 4; ++p) u[p] = q.x[p] * k[0], v[p] = q.y[p] * k[1];
    gpu::quadSample(q, 0, u, v, depth);
    for (int p = 0; p < 4; ++p) {
        const float w = q.varyings[1][2][p] <= depth[p][0] ? discWeight(q.varyings[1][0][p], q.varyings[1][1][p]) : 0.0f;
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = q.varyings[0][i][p] * w;
        q.color[0][3][p] = kAdditive ? 0.0f : q.varyings[0][3][p] * w;
    }
}

// The half-size depth: the nearest of the 2 × 2 pixels' samples.
void fpParticleDepth(FragmentQuad& q) {
    const float* k = q.constants;
    const uint32_t sx = static_cast<uint32_t>(k[0]), sy = static_cast<uint32_t>(k[1]);
    const float W = k[2], H = k[3];
    const float texW = W * static_cast<float>(sx), texH = H * static_cast<float>(sy);
    float nearest[4] = {2.0f, 2.0f, 2.0f, 2.0f};
    for (uint32_t j = 0; j < 2 * sy; ++j)
        for (uint32_t i = 0; i < 2 * sx; ++i) {
            float u[4], v[4], d[4][4];
            for (int p = 0; p < 4; ++p) {
                const float tx = std::min(std::floor(q.x[p]) * 2.0f * static_cast<float>(sx) + static_cast<float>(i), texW - 1.0f);
                const float ty = std::min(std::floor(q.y[p]) * 2.0f * static_cast<float>(sy) + static_cast<float>(j), texH - 1.0f);
                u[p] = (tx + 0.5f) / texW, v[p] = (ty + 0.5f) / texH;
            }
            gpu::quadSample(q, 0, u, v, d);
            for (int p = 0; p < 4; ++p) nearest[p] = std::min(nearest[p], d[p][0]);
        }
    for (int p = 0; p < 4; ++p) {
        const float z = viewDepthOf(nearest[p], k + 4);
        for (int i = 0; i < 4; ++i) q.color[0][i][p] = z;
    }
}

// The depth-aware upsample: of the 4 half-size texels around the pixel, the one whose depth is
// nearest the pixel's (ties: the first in row order).
void fpParticleComposite(FragmentQuad& q) {
    const float* k = q.constants;
    const uint32_t sx = static_cast<uint32_t>(k[0]), sy = static_cast<uint32_t>(k[1]);
    const float W = k[2], H = k[3], Wh = k[8], Hh = k[9];
    const float texW = W * static_cast<float>(sx), texH = H * static_cast<float>(sy);
    float u[4], v[4], full[4][4];
    for (int p = 0; p < 4; ++p) {
        u[p] = (std::floor(q.x[p]) * static_cast<float>(sx) + 0.5f) / texW;
        v[p] = (std::floor(q.y[p]) * static_cast<float>(sy) + 0.5f) / texH;
    }
    gpu::quadSample(q, 0, u, v, full);
    float best[4], bu[4], bv[4];
    for (int c = 0; c < 4; ++c) {
        float cu[4], cv[4], d[4][4];
        for (int p = 0; p < 4; ++p) {
            const float hx = std::clamp(std::floor(q.x[p] * 0.5f - 0.5f) + static_cast<float>(c & 1), 0.0f, Wh - 1.0f);
            const float hy = std::clamp(std::floor(q.y[p] * 0.5f - 0.5f) + static_cast<float>(c >> 1), 0.0f, Hh - 1.0f);
            cu[p] = (hx + 0.5f) / Wh, cv[p] = (hy + 0.5f) / Hh;
        }
        gpu::quadSample(q, 1, cu, cv, d);
        for (int p = 0; p < 4; ++p) {
            const float diff = std::abs(d[p][0] - viewDepthOf(full[p][0], k + 4));
            if (c == 0 || diff < best[p]) best[p] = diff, bu[p] = cu[p], bv[p] = cv[p];
        }
    }
    float col[4][4];
    gpu::quadSample(q, 2, bu, bv, col);
    for (int p = 0; p < 4; ++p)
        for (int i = 0; i < 4; ++i) q.color[0][i][p] = col[p][i];
}

// A corona: a glow falling to 0 at the quad's inscribed circle and a thin horizontal streak.
void fpCorona(FragmentQuad& q) {
    constexpr float kFall = 6.0f;
    const float edge = std::exp(-kFall);
    for (int p = 0; p < 4; ++p) {
        const float u = q.varyings[1][0][p], v = q.varyings[1][1][p];
        const float d = u * u + v * v;
        float w = 0.0f;
        if (d < 1.0f) w = (std::exp(-kFall * d) - edge) / (1.0f - edge) + 0.35f * std::exp(-300.0f * v * v) * (1.0f - std::abs(u));
        for (int i = 0; i < 3; ++i) q.color[0][i][p] = q.varyings[0][i][p] * w;
        q.color[0][3][p] = 0.2126f * q.color[0][0][p] + 0.7152f * q.color[0][1][p] + 0.0722f * q.color[0][2][p];
    }
}

}  // namespace

void registerPrograms(gpu::ProgramRegistry& r) {
    r.addVertex(kVpParticle, {"particle quad", vpParticle, 2});
    r.addFragment(kFpParticle, {"particle (premultiplied)", fpParticle<false>, 2, false});
    r.addFragment(kFpParticleAdditive, {"particle (additive)", fpParticle<true>, 2, false});
    r.addFragment(kFpCorona, {"corona", fpCorona, 2, false});
    r.addFragment(kFpParticleHalf, {"particle (premultiplied, half resolution)", fpParticleHalf<false>, 2, false});
    r.addFragment(kFpParticleHalfAdditive, {"particle (additive, half resolution)", fpParticleHalf<true>, 2, false});
    r.addFragment(kFpParticleDepth, {"particles' half-size depth", fpParticleDepth, 0, false});
    r.addFragment(kFpParticleComposite, {"particles' depth-aware upsample", fpParticleComposite, 0, false});
    r.addVertex(kVpGeometryStatic, {"geometry (baked light)", vpGeometryStatic, 6});
    r.addVertex(kVpGeometryDynamic, {"geometry (SH light)", vpGeometryDynamic, 6});
    r.addVertex(kVpFullScreen, {"full screen", vpFullScreen, 1});
    r.addFragment(kFpGBuffer, {"g-buffer", fpGBuffer<false>, 6, false});
    r.addFragment(kFpGBufferMasked, {"g-buffer (alpha mask)", fpGBuffer<true>, 6, true});
    r.addFragment(kFpSky, {"sky", fpSky, 0, false});
    r.addFragment(kFpResolve, {"resolve", fpResolve, 1, false});
    r.addFragment(kFpToneMap, {"tone map", fpToneMap, 1, false});
    r.addFragment(kFpLogLuminance, {"log luminance", fpLogLuminance, 0, false});
    r.addFragment(kFpLuminanceReduce, {"luminance reduction", fpLuminanceReduce, 0, false});
    r.addFragment(kFpAdapt, {"adaptation", fpAdapt, 0, false});
    r.addFragment(kFpGrade, {"colour grading", fpGrade, 1, false});
    r.addFragment(kFpVignette, {"vignette", fpVignette, 1, false});
    r.addVertex(kVpForwardStatic, {"forward (baked light)", vpForward<false>, 4});
    r.addVertex(kVpForwardDynamic, {"forward (SH light)", vpForward<true>, 4});
    r.addFragment(kFpTransparentCover, {"transparent (cover)", fpTransparentCover, 1, false});
    r.addFragment(kFpTransparent, {"transparent (lit)", fpTransparent, 4, false});
    r.addFragment(kFpGrain, {"film grain", fpGrain, 0, false});
    r.addVertex(kVpLightVolume, {"light volume", vpLightVolume, 0});
    r.addFragment(kFpLightPoint, {"point light", fpLight<kFpLightPoint, false>, 0, false});
    r.addFragment(kFpLightSpot, {"spot light", fpLight<kFpLightSpot, false>, 0, false});
    r.addFragment(kFpLightFrankenstein, {"Frankenstein light (point part)", fpLight<kFpLightFrankenstein, false>, 0, false});
    r.addFragment(kFpLightSpotShadowed, {"spot light (shadowed)", fpLight<kFpLightSpot, true>, 0, false});
    r.addVertex(kVpSunShadow, {"sun cascade shadow map", vpSunShadow, 0});
    r.addFragment(kFpSunMask, {"sun-occlusion mask", fpSunMask, 0, true});
    r.addFragment(kFpSun, {"sun cascade", fpSun<false>, 0, false});
    r.addFragment(kFpSunReduced, {"sun cascade (reduced MSAA)", fpSun<true>, 0, false});
    registerPostPrograms(r);
}

}  // namespace cf::render
