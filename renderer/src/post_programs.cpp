// The HDR post chain's fragment programs (docs/RENDERER.md "Post chain"): motion blur (McGuire et
// al. 2012, "A Reconstruction Filter for Plausible Motion Blur", simplified), depth of field (a
// half-resolution disc gather) and bloom (a bright pass, a 1/2 … 1/16 chain, separable blurs added
// back up). Every program runs on a full-screen triangle into an RGBA16F target; images are read
// nearest at texel centres unless a bilinear fetch is the point (the downsample's box, the
// upsample). A program that leaves a pixel "as it is" writes the texel it read, which the FP16
// target stores back bit for bit: the switches' "off changes nothing here" tests rely on it.
#include <algorithm>
#include <array>
#include <cmath>

#include "programs.h"

namespace cf::render {

namespace {

using gpu::FragmentQuad;

inline float saturate(float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; }
inline float dot4(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]; }
inline float luminance(const float* c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; }

// Nearest texel (tx, ty) of a `tw` × `th` texture on `unit`, per pixel; clamped to the texture.
inline void fetch(FragmentQuad& q, uint32_t unit, const float tx[4], const float ty[4], float tw, float th, float out[4][4]) {
    float u[4], v[4];
    for (int p = 0; p < 4; ++p) {
        u[p] = (std::clamp(tx[p], 0.0f, tw - 1.0f) + 0.5f) / tw;
        v[p] = (std::clamp(ty[p], 0.0f, th - 1.0f) + 0.5f) / th;
    }
    gpu::quadSample(q, unit, u, v, out);
}

inline void pixelOf(const FragmentQuad& q, float px[4], float py[4]) {
    for (int p = 0; p < 4; ++p) px[p] = std::floor(q.x[p]), py[p] = std::floor(q.y[p]);
}

inline void writeTexel(FragmentQuad& q, int p, const float c[4]) {
    for (int i = 0; i < 4; ++i) q.color[0][i][p] = c[i];
}

// The view depth (metres, positive) of a stored depth `d` at NDC (x, y), from the inverse
// projection's z and w rows; the sky (d = 1) and anything beyond are kFarDepth.
constexpr float kFarDepth = 1e6f;
inline float viewDepth(const float* rowZ, const float* rowW, float ndcX, float ndcY, float d) {
    if (d >= 1.0f) return kFarDepth;
    const float v[4] = {ndcX, ndcY, 2.0f * d - 1.0f, 1.0f};
    const float z = dot4(rowZ, v), w = dot4(rowW, v);
    if (w == 0.0f) return kFarDepth;
    return std::clamp(-z / w, 0.0f, kFarDepth);
}

// RT2's R, G (128 + 4 · motion in pixels) → motion in pixels, scaled by the shutter and clamped to
// the longest blur.
inline void decodeMotion(const float rt2[4], float scale, float maxPx, float m[3]) {
    const auto step = [](float c) { return (std::nearbyint(c * 255.0f) - 128.0f) / kMotionStepsPerPixel; };
    m[0] = step(rt2[0]) * scale, m[1] = step(rt2[1]) * scale;
    m[2] = std::sqrt(m[0] * m[0] + m[1] * m[1]);
    if (m[2] > maxPx) {
        const float s = maxPx / m[2];
        m[0] *= s, m[1] *= s, m[2] = maxPx;
    }
}

// kFpMotionTileMax: one pixel per kMotionTile² tile; out = the longest scaled motion (x, y,
// length) of the tile's pixels. Unit 0 = RT2 (super-sampled, nearest).
//   0: W, H, samples across, down      1: tile side, shutter scale, longest blur (px), 0
void fpMotionTileMax(FragmentQuad& q) {
    const float* k = q.constants;
    const float W = k[0], H = k[1], sx = k[2], sy = k[3], T = k[4];
    float tx[4], ty[4];
    pixelOf(q, tx, ty);
    float best[4][3] = {};
    for (float j = 0; j < T; ++j)
        for (float i = 0; i < T; ++i) {
            float u[4], v[4], rt2[4][4];
            for (int p = 0; p < 4; ++p) {
                u[p] = std::min(tx[p] * T + i, W - 1.0f) * sx;
                v[p] = std::min(ty[p] * T + j, H - 1.0f) * sy;
            }
            fetch(q, 0, u, v, W * sx, H * sy, rt2);
            for (int p = 0; p < 4; ++p) {
                float m[3];
                decodeMotion(rt2[p], k[5], k[6], m);
                if (m[2] > best[p][2]) best[p][0] = m[0], best[p][1] = m[1], best[p][2] = m[2];
            }
        }
    for (int p = 0; p < 4; ++p) {
        const float c[4] = {best[p][0], best[p][1], best[p][2], 1.0f};
        writeTexel(q, p, c);
    }
}

// kFpMotionNeighbourMax: the longest of the tile's and its 8 neighbours' maxima, so a pixel next
// to a fast mover's tile gathers along its motion too. Unit 0 = the tile maxima (nearest).
//   0: tiles across, down, 0, 0
void fpMotionNeighbourMax(FragmentQuad& q) {
    const float* k = q.constants;
    float tx[4], ty[4];
    pixelOf(q, tx, ty);
    float best[4][4] = {};
    for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i) {
            float u[4], v[4], t[4][4];
            for (int p = 0; p < 4; ++p) u[p] = tx[p] + static_cast<float>(i), v[p] = ty[p] + static_cast<float>(j);
            fetch(q, 0, u, v, k[0], k[1], t);
            for (int p = 0; p < 4; ++p)
                if (t[p][2] > best[p][2]) std::copy(t[p], t[p] + 4, best[p]);
        }
    for (int p = 0; p < 4; ++p) best[p][3] = 1.0f, writeTexel(q, p, best[p]);
}

inline float cone(float dist, float v) { return v > 0.0f ? saturate(1.0f - dist / v) : 0.0f; }
inline float cylinder(float dist, float v) {
    const float e0 = 0.95f * v, e1 = 1.05f * v;
    const float t = e1 > e0 ? saturate((dist - e0) / (e1 - e0)) : (dist < v ? 0.0f : 1.0f);
    return 1.0f - t * t * (3.0f - 2.0f * t);
}
// 1 when `a` is in front of `b` (closer), fading to 0 over the soft extent behind it.
inline float softDepthCompare(float a, float b, float extent) { return saturate(1.0f - (a - b) / extent); }

// kFpMotionBlur: McGuire's reconstruction filter. A pixel whose tile neighbourhood moves less
// than kMotionBlurMinPx is written as it is (a static frame is bit-identical to motion blur off);
// otherwise up to kMotionBlurTaps taps along the neighbourhood's longest motion, each weighted by
// whether it is in front and blurs over this pixel (its own motion's cone), is behind and this
// pixel blurs over it, or both blur (the cylinders). Velocities here are half the blur's length.
// Units: 0 = the HDR image, 1 = RT2, 2 = the neighbourhood maxima, 3 = depth (raw); 1 and 3
// super-sampled, all nearest.
//   0: W, H, samples across, down          1: tile side, shutter scale, longest blur (px), taps
//   2: inverse projection row z            3: inverse projection row w
//   4: tiles across, down, 0, 0
void fpMotionBlur(FragmentQuad& q) {
    const float* k = q.constants;
    const float W = k[0], H = k[1], sx = k[2], sy = k[3], T = k[4], scale = k[5], maxPx = k[6];
    const int taps = static_cast<int>(k[7]);
    const float* rowZ = k + 8;
    const float* rowW = k + 12;
    float px[4], py[4];
    pixelOf(q, px, py);
    float centre[4][4], nm[4][4];
    fetch(q, 0, px, py, W, H, centre);
    {
        float tu[4], tv[4];
        for (int p = 0; p < 4; ++p) tu[p] = std::floor(px[p] / T), tv[p] = std::floor(py[p] / T);
        fetch(q, 2, tu, tv, k[16], k[17], nm);
    }
    bool moving[4], any = false;
    for (int p = 0; p < 4; ++p) any |= moving[p] = nm[p][2] >= kMotionBlurMinPx;
    for (int p = 0; p < 4; ++p) writeTexel(q, p, centre[p]);
    if (!any) return;  // the dynamic branch: nothing moves near this quad, nothing more is read

    const float tw = W * sx, th = H * sy;
    auto ndcX = [&](float x) { return 2.0f * (x + 0.5f) / W - 1.0f; };
    auto ndcY = [&](float y) { return 1.0f - 2.0f * (y + 0.5f) / H; };
    float sxs[4], sys[4], rt2[4][4], depth[4][4];
    for (int p = 0; p < 4; ++p) sxs[p] = px[p] * sx, sys[p] = py[p] * sy;
    fetch(q, 1, sxs, sys, tw, th, rt2);
    fetch(q, 3, sxs, sys, tw, th, depth);
    float vX[4], zX[4], weight[4], sum[4][3];
    for (int p = 0; p < 4; ++p) {
        float m[3];
        decodeMotion(rt2[p], scale, maxPx, m);
        vX[p] = std::max(0.5f * m[2], 0.5f);
        zX[p] = viewDepth(rowZ, rowW, ndcX(px[p]), ndcY(py[p]), depth[p][0]);
        weight[p] = 1.0f / vX[p];
        for (int c = 0; c < 3; ++c) sum[p][c] = centre[p][c] * weight[p];
    }
    // The taps the quad's longest neighbourhood motion needs (one per 3 px of blur, at least 4, at
    // most `taps`): the neighbourhood maximum is one per tile and a quad never straddles tiles, so
    // every pixel of a tile takes the same count and no seam shows between quads.
    float longest = 0.0f;
    for (int p = 0; p < 4; ++p) longest = std::max(longest, nm[p][2]);
    const int n = std::clamp(2 * static_cast<int>(std::ceil(longest / 6.0f)), 4, taps);
    for (int i = 0; i < n; ++i) {
        float yx[4], yy[4], dist[4];
        for (int p = 0; p < 4; ++p) {
            // A checkerboard jitter of a quarter step hides the taps' banding; fixed, so the image
            // is the same every run.
            const float jitter = (static_cast<int>(px[p] + py[p]) & 1) ? 0.25f : -0.25f;
            const float t = -1.0f + 2.0f * (static_cast<float>(i) + 1.0f + jitter) / static_cast<float>(n + 1);
            yx[p] = std::clamp(std::nearbyint(px[p] + 0.5f * nm[p][0] * t), 0.0f, W - 1.0f);
            yy[p] = std::clamp(std::nearbyint(py[p] + 0.5f * nm[p][1] * t), 0.0f, H - 1.0f);
            dist[p] = std::hypot(yx[p] - px[p], yy[p] - py[p]);
        }
        float cY[4][4], rY[4][4], dY[4][4], ysx[4], ysy[4];
        for (int p = 0; p < 4; ++p) ysx[p] = yx[p] * sx, ysy[p] = yy[p] * sy;
        fetch(q, 0, yx, yy, W, H, cY);
        fetch(q, 1, ysx, ysy, tw, th, rY);
        fetch(q, 3, ysx, ysy, tw, th, dY);
        for (int p = 0; p < 4; ++p) {
            if (!moving[p]) continue;
            float m[3];
            decodeMotion(rY[p], scale, maxPx, m);
            const float vY = 0.5f * m[2];
            const float zY = viewDepth(rowZ, rowW, ndcX(yx[p]), ndcY(yy[p]), dY[p][0]);
            const float extent = std::max(0.05f, 0.02f * std::min(zX[p], zY));
            const float f = softDepthCompare(zY, zX[p], extent);  // Y in front of X
            const float b = softDepthCompare(zX[p], zY, extent);  // Y behind X
            const float a = f * cone(dist[p], vY) + b * cone(dist[p], vX[p]) + cylinder(dist[p], vY) * cylinder(dist[p], vX[p]) * 2.0f;
            weight[p] += a;
            for (int c = 0; c < 3; ++c) sum[p][c] += a * cY[p][c];
        }
    }
    for (int p = 0; p < 4; ++p) {
        if (!moving[p]) continue;
        for (int c = 0; c < 3; ++c) q.color[0][c][p] = sum[p][c] / weight[p];
        q.color[0][3][p] = 1.0f;
    }
}

// The signed circle of confusion (radius, full-resolution pixels; + far, − near) at view depth z:
// behind the focus the thin lens's scale · (1 − focus / z), → scale at infinity; in front of it a
// gentler scale · (z − focus) / focus, → −scale at the camera (the lens's own near field grows
// without bound, which would smear the street under the camera).
inline float circleOfConfusion(float z, float focus, float scale, float limit) {
    const float c = z >= focus ? scale * (1.0f - focus / z) : scale * (z - focus) / focus;
    return std::clamp(c, -limit, limit);
}

// kFpDofDownsample: per half-resolution pixel, its 2 × 2 pixels' average colour and the circle of
// confusion of the closest of them (in half-resolution pixels), so a sharp foreground's edge keeps
// its own. Units: 0 = the HDR image (nearest), 1 = depth (raw, super-sampled).
//   0: W, H, samples across, down     1, 2: inverse projection rows z, w
//   3: focus distance, CoC scale (px), CoC limit (px), 0
void fpDofDownsample(FragmentQuad& q) {
    const float* k = q.constants;
    const float W = k[0], H = k[1], sx = k[2], sy = k[3];
    float hx[4], hy[4];
    pixelOf(q, hx, hy);
    float sum[4][3] = {}, closest[4];
    for (float& z : closest) z = 2.0f * kFarDepth;
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
            float fx[4], fy[4], fsx[4], fsy[4], c[4][4], d[4][4];
            for (int p = 0; p < 4; ++p) {
                fx[p] = std::min(2.0f * hx[p] + static_cast<float>(i), W - 1.0f);
                fy[p] = std::min(2.0f * hy[p] + static_cast<float>(j), H - 1.0f);
                fsx[p] = fx[p] * sx, fsy[p] = fy[p] * sy;
            }
            fetch(q, 0, fx, fy, W, H, c);
            fetch(q, 1, fsx, fsy, W * sx, H * sy, d);
            for (int p = 0; p < 4; ++p) {
                for (int ch = 0; ch < 3; ++ch) sum[p][ch] += c[p][ch];
                const float z = viewDepth(k + 4, k + 8, 2.0f * (fx[p] + 0.5f) / W - 1.0f, 1.0f - 2.0f * (fy[p] + 0.5f) / H, d[p][0]);
                closest[p] = std::min(closest[p], z);
            }
        }
    for (int p = 0; p < 4; ++p) {
        for (int ch = 0; ch < 3; ++ch) q.color[0][ch][p] = sum[p][ch] * 0.25f;
        q.color[0][3][p] = 0.5f * circleOfConfusion(closest[p], k[12], k[13], k[14]);
    }
}

// The disc of the depth-of-field gather: kDofTaps points of Vogel's golden-angle spiral in the
// unit disc (even coverage for any count).
const std::array<std::array<float, 3>, kDofTaps>& dofDisc() {
    static const auto disc = [] {
        std::array<std::array<float, 3>, kDofTaps> d{};
        for (uint32_t i = 0; i < kDofTaps; ++i) {
            const float r = std::sqrt((static_cast<float>(i) + 0.5f) / static_cast<float>(kDofTaps));
            const float a = static_cast<float>(i) * 2.39996323f;
            d[i] = {r * std::cos(a), r * std::sin(a), r};
        }
        return d;
    }();
    return disc;
}

// kFpDofBlur: at half resolution, a disc of radius |CoC| gathered; a tap counts as far as its own
// circle reaches this pixel (scatter as gather), so a sharp foreground does not bleed into the
// blurred background behind it. Unit 0 = the downsampled image (nearest).
//   0: half width, half height, 0, 0
void fpDofBlur(FragmentQuad& q) {
    const float* k = q.constants;
    float hx[4], hy[4], centre[4][4];
    pixelOf(q, hx, hy);
    fetch(q, 0, hx, hy, k[0], k[1], centre);
    float R[4], weight[4], sum[4][3];
    bool any = false;
    for (int p = 0; p < 4; ++p) {
        writeTexel(q, p, centre[p]);
        R[p] = std::abs(centre[p][3]);
        any |= R[p] >= 0.5f * kDofSharpCoc;
        weight[p] = 1.0f;
        for (int c = 0; c < 3; ++c) sum[p][c] = centre[p][c];
    }
    if (!any) return;
    for (const auto& t : dofDisc()) {
        float tx[4], ty[4], c[4][4], dist[4];
        for (int p = 0; p < 4; ++p) {
            tx[p] = std::nearbyint(hx[p] + t[0] * R[p]);
            ty[p] = std::nearbyint(hy[p] + t[1] * R[p]);
            dist[p] = std::hypot(tx[p] - hx[p], ty[p] - hy[p]);
        }
        fetch(q, 0, tx, ty, k[0], k[1], c);
        for (int p = 0; p < 4; ++p) {
            const float w = saturate(std::abs(c[p][3]) - dist[p] + 1.0f);
            weight[p] += w;
            for (int ch = 0; ch < 3; ++ch) sum[p][ch] += w * c[p][ch];
        }
    }
    for (int p = 0; p < 4; ++p) {
        if (R[p] < 0.5f * kDofSharpCoc) continue;
        for (int c = 0; c < 3; ++c) q.color[0][c][p] = sum[p][c] / weight[p];
    }
}

// kFpDofComposite: the pixel's own circle of confusion; below kDofSharpCoc it is written as it is,
// above it blends to the blurred image (bilinear from half resolution) over two pixels of CoC.
// Units: 0 = the HDR image (nearest), 1 = the blurred half-resolution image (bilinear), 2 = depth.
//   0: W, H, samples across, down     1, 2: inverse projection rows z, w
//   3: focus distance, CoC scale (px), CoC limit (px), 0
void fpDofComposite(FragmentQuad& q) {
    const float* k = q.constants;
    const float W = k[0], H = k[1], sx = k[2], sy = k[3];
    float px[4], py[4], psx[4], psy[4], centre[4][4], d[4][4];
    pixelOf(q, px, py);
    for (int p = 0; p < 4; ++p) psx[p] = px[p] * sx, psy[p] = py[p] * sy;
    fetch(q, 0, px, py, W, H, centre);
    fetch(q, 2, psx, psy, W * sx, H * sy, d);
    float t[4];
    bool any = false;
    for (int p = 0; p < 4; ++p) {
        writeTexel(q, p, centre[p]);
        const float z = viewDepth(k + 4, k + 8, 2.0f * (px[p] + 0.5f) / W - 1.0f, 1.0f - 2.0f * (py[p] + 0.5f) / H, d[p][0]);
        const float coc = std::abs(circleOfConfusion(z, k[12], k[13], k[14]));
        t[p] = coc < kDofSharpCoc ? -1.0f : saturate((coc - kDofSharpCoc) * 0.5f);
        any |= t[p] >= 0.0f;
    }
    if (!any) return;
    float blurred[4][4];
    gpu::quadSample(q, 1, q.varyings[0][0], q.varyings[0][1], blurred);
    for (int p = 0; p < 4; ++p) {
        if (t[p] < 0.0f) continue;
        for (int c = 0; c < 3; ++c) q.color[0][c][p] = centre[p][c] + (blurred[p][c] - centre[p][c]) * t[p];
    }
}

// kFpBloomBright: per half-resolution pixel, its 2 × 2 pixels' radiance above the threshold (each
// pixel scaled by (L − threshold) / L of its luminance L; 0 at or below it), averaged. Unit 0 =
// the HDR image (nearest).
//   0: W, H, threshold, 0
void fpBloomBright(FragmentQuad& q) {
    const float* k = q.constants;
    float hx[4], hy[4];
    pixelOf(q, hx, hy);
    float sum[4][3] = {};
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
            float fx[4], fy[4], c[4][4];
            for (int p = 0; p < 4; ++p) fx[p] = 2.0f * hx[p] + static_cast<float>(i), fy[p] = 2.0f * hy[p] + static_cast<float>(j);
            fetch(q, 0, fx, fy, k[0], k[1], c);
            for (int p = 0; p < 4; ++p) {
                const float L = luminance(c[p]);
                if (!(L > k[2])) continue;
                const float f = (L - k[2]) / L;
                for (int ch = 0; ch < 3; ++ch) sum[p][ch] += c[p][ch] * f;
            }
        }
    for (int p = 0; p < 4; ++p) {
        for (int ch = 0; ch < 3; ++ch) q.color[0][ch][p] = sum[p][ch] * 0.25f;
        q.color[0][3][p] = 1.0f;
    }
}

// kFpBloomDown: the next level, four bilinear taps a source texel diagonally off the pixel's
// centre: a 4 × 4 tent (1 2 2 1 per axis) of the level above. Unit 0 = that level (bilinear).
//   0: 1 / source width, 1 / source height, 0, 0
void fpBloomDown(FragmentQuad& q) {
    const float* k = q.constants;
    float sum[4][3] = {};
    for (int j = -1; j <= 1; j += 2)
        for (int i = -1; i <= 1; i += 2) {
            float u[4], v[4], c[4][4];
            for (int p = 0; p < 4; ++p) u[p] = q.varyings[0][0][p] + static_cast<float>(i) * k[0], v[p] = q.varyings[0][1][p] + static_cast<float>(j) * k[1];
            gpu::quadSample(q, 0, u, v, c);
            for (int p = 0; p < 4; ++p)
                for (int ch = 0; ch < 3; ++ch) sum[p][ch] += c[p][ch];
        }
    for (int p = 0; p < 4; ++p) {
        for (int ch = 0; ch < 3; ++ch) q.color[0][ch][p] = sum[p][ch] * 0.25f;
        q.color[0][3][p] = 1.0f;
    }
}

// kFpBloomBlur: one axis of the 9-tap binomial kernel (1 8 28 56 70 56 28 8 1) / 256, nearest
// taps a texel apart along (du, dv). Zero in, zero out: light spreads at most 4 texels a pass.
//   0: du, dv (one texel along the axis, in texture coordinates), width, height
void fpBloomBlur(FragmentQuad& q) {
    static constexpr float kWeights[9] = {1, 8, 28, 56, 70, 56, 28, 8, 1};
    const float* k = q.constants;
    float px[4], py[4];
    pixelOf(q, px, py);
    const float ax = k[0] > 0.0f ? 1.0f : 0.0f, ay = k[1] > 0.0f ? 1.0f : 0.0f;
    float sum[4][3] = {};
    for (int i = -4; i <= 4; ++i) {
        float tx[4], ty[4], c[4][4];
        for (int p = 0; p < 4; ++p) tx[p] = px[p] + ax * static_cast<float>(i), ty[p] = py[p] + ay * static_cast<float>(i);
        fetch(q, 0, tx, ty, k[2], k[3], c);
        const float w = kWeights[i + 4] * (1.0f / 256.0f);
        for (int p = 0; p < 4; ++p)
            for (int ch = 0; ch < 3; ++ch) sum[p][ch] += w * c[p][ch];
    }
    for (int p = 0; p < 4; ++p) {
        for (int ch = 0; ch < 3; ++ch) q.color[0][ch][p] = sum[p][ch];
        q.color[0][3][p] = 1.0f;
    }
}

// kFpBloomAdd: unit 0 (nearest, the target's size) · k0.x + unit 1 (bilinear, any size) · k0.y:
// a level plus the sum of the levels below it, upsampled; and the composite, the HDR image plus the
// bloom · intensity (a bloom of 0 leaves the image as it is).
//   0: a scale, b scale, width, height
void fpBloomAdd(FragmentQuad& q) {
    const float* k = q.constants;
    float px[4], py[4], a[4][4], b[4][4];
    pixelOf(q, px, py);
    fetch(q, 0, px, py, k[2], k[3], a);
    gpu::quadSample(q, 1, q.varyings[0][0], q.varyings[0][1], b);
    for (int p = 0; p < 4; ++p) {
        for (int c = 0; c < 3; ++c) q.color[0][c][p] = a[p][c] * k[0] + b[p][c] * k[1];
        q.color[0][3][p] = 1.0f;
    }
}

}  // namespace

void registerPostPrograms(gpu::ProgramRegistry& r) {
    r.addFragment(kFpMotionTileMax, {"motion blur tile max", fpMotionTileMax, 1, false});
    r.addFragment(kFpMotionNeighbourMax, {"motion blur neighbour max", fpMotionNeighbourMax, 1, false});
    r.addFragment(kFpMotionBlur, {"motion blur", fpMotionBlur, 1, false});
    r.addFragment(kFpDofDownsample, {"depth of field downsample", fpDofDownsample, 1, false});
    r.addFragment(kFpDofBlur, {"depth of field blur", fpDofBlur, 1, false});
    r.addFragment(kFpDofComposite, {"depth of field composite", fpDofComposite, 1, false});
    r.addFragment(kFpBloomBright, {"bloom bright pass", fpBloomBright, 1, false});
    r.addFragment(kFpBloomDown, {"bloom downsample", fpBloomDown, 1, false});
    r.addFragment(kFpBloomBlur, {"bloom blur", fpBloomBlur, 1, false});
    r.addFragment(kFpBloomAdd, {"bloom add", fpBloomAdd, 1, false});
}

}  // namespace cf::render
