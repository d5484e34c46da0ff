// The post chain after the HDR effects (docs/RENDERER.md "Post chain: exposure, tone map, grading,
// vignette"): the log-average luminance the RSX reduces against the CPU's from frame.exr's pixels,
// the temporal adaptation's convergence after a camera cut, the white point, the .cube parser and
// the LUT pass, the vignette, golden images and determinism over SPUs and allocators.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "renderer/color_lut.h"
#include "renderer/frame.h"
#include "renderer/scene_spec.h"
#include "support/cube_text.h"
#include "support/effects.h"
#include "support/png.h"
#include "support/reduced_street.h"

namespace cf::render {
namespace {

using testing::cubeText;
using testing::reducedStreet;
using testing::smallFrame;

// Every post pass but the ones a test looks at off, so each test sees its own effect only.
RenderOptions postOff() { return testing::withoutEffects(smallFrame()); }

FrameResult renderOne(const RenderOptions& o, uint64_t frame = 2, const Camera* camera = nullptr) {
    auto r = FrameRenderer::create(reducedStreet(), o);
    EXPECT_TRUE(r) << (r ? "" : r.error().message());
    if (!r) return {};
    auto f = (*r)->render(frame, camera ? *camera : reducedStreet().cameras[0]);
    EXPECT_TRUE(f) << (f ? "" : f.error().message());
    return f ? std::move(*f) : FrameResult{};
}

double luminance(const float* p) { return 0.27 * p[0] + 0.67 * p[1] + 0.06 * p[2]; }

// The seed's log-average from the HDR image's pixels (frame.exr), in double.
double cpuLogAverage(const FrameImages& img) {
    double sum = 0;
    const size_t n = size_t{img.width} * img.height;
    for (size_t i = 0; i < n; ++i) sum += std::log(1e-4 + std::max(luminance(&img.hdr[i * 4]), 0.0));
    return std::exp(sum / static_cast<double>(n));
}

float srgbDecode(uint8_t v) {
    const float c = static_cast<float>(v) / 255.0f;
    return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

test::Rgba8Image asImage(const FrameImages& img) { return {img.width, img.height, img.ldr}; }

std::string writeFile(const std::string& name, const std::string& text) {
    const std::string path = (std::filesystem::temp_directory_path() / ("cellframe_exposure_" + name)).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
}


// ---- the log-average ---------------------------------------------------------------------------

// The RSX's chain (log(δ + L) over 4 × 4 pixels, 4 × 4 reductions in FP16 hi/lo pairs) against
// the CPU's mean over frame.exr's pixels, at the small frame and at an odd size whose edge texels
// cover fewer pixels (a chain that weighted them as full ones would be off by far more).
TEST(Exposure, RsxLogAverageMatchesTheCpusFromFrameExr) {
    for (auto [w, h] : {std::pair{160u, 96u}, std::pair{157u, 93u}, std::pair{61u, 9u}}) {
        RenderOptions o = postOff();
        o.autoExposure = true;
        o.width = w, o.height = h;
        const FrameResult f = renderOne(o);
        const double cpu = cpuLogAverage(f.images);
        ASSERT_GT(cpu, 1e-3);
        EXPECT_NEAR(f.stats.sceneLuminance / cpu, 1.0, 1e-4) << w << "x" << h << ": RSX " << f.stats.sceneLuminance << ", CPU " << cpu;
        // The first frame has no history: the adapted value is this frame's.
        EXPECT_NEAR(f.stats.adaptedLuminance / f.stats.sceneLuminance, 1.0, 1e-3);
    }
}

// ---- the adaptation ------------------------------------------------------------------------------

// A bright-to-dark camera cut: the adapted luminance follows L_n = L_{n−1} + α (S_n − L_{n−1}),
// α = 1 − exp(−rate · dt), so from A it is within `tol` of the new steady value B after
// N = ⌈ln(tol · B / |A − B|) / ln(1 − α)⌉ frames (docs/RENDERER.md) — not sooner, not later.
TEST(Exposure, AdaptationConvergesAfterACameraCutInTheDocumentedFrames) {
    RenderOptions o = postOff();
    o.autoExposure = true;
    o.adaptationRate = 6.0f;  // α = 1 − e^(−0.2) at 30 frames a second
    const Camera bright = reducedStreet().cameras[0];
    Camera dark = bright;
    dark.world = bright.world * glm::rotate(glm::mat4(1.0f), -1.2f, glm::vec3(1, 0, 0));  // down at the road
    auto r = FrameRenderer::create(reducedStreet(), o);
    ASSERT_TRUE(r) << r.error().message();
    uint64_t frame = 0;
    float adapted = 0;
    for (int i = 0; i < 2; ++i, ++frame) {  // the bright view (the first frame takes its value directly)
        auto f = (*r)->render(frame, bright, false);
        ASSERT_TRUE(f) << f.error().message();
        adapted = f->stats.adaptedLuminance;
    }
    const double alpha = 1.0 - std::exp(-6.0 * o.frameSeconds);
    const double tol = 0.05;
    std::vector<double> scene, adaptedAfter;
    for (int i = 0; i < 30; ++i, ++frame) {
        auto f = (*r)->render(frame, dark, false);
        ASSERT_TRUE(f) << f.error().message();
        scene.push_back(f->stats.sceneLuminance);
        adaptedAfter.push_back(f->stats.adaptedLuminance);
    }
    const double A = adapted, B = scene[0];
    ASSERT_GT(A / B, 1.5) << "the cut must be bright to dark: A " << A << ", B " << B;
    // Each frame's step is the blend the ROP does (FP16: within 0.3 %).
    double prev = A;
    for (size_t n = 0; n < adaptedAfter.size(); ++n) {
        const double expect = prev + alpha * (scene[n] - prev);
        EXPECT_NEAR(adaptedAfter[n] / expect, 1.0, 3e-3) << "frame " << n + 1 << " after the cut";
        prev = adaptedAfter[n];
    }
    const int N = static_cast<int>(std::ceil(std::log(tol * B / std::fabs(A - B)) / std::log(1.0 - alpha)));
    std::printf("cut: A %.4f, B %.4f, alpha %.4f: N = %d frames to within %.0f %%\n", A, B, alpha, N, tol * 100);
    ASSERT_GE(N, 2);
    ASSERT_LT(static_cast<size_t>(N), adaptedAfter.size());
    auto within = [&](int n) { return std::fabs(adaptedAfter[static_cast<size_t>(n - 1)] - scene[static_cast<size_t>(n - 1)]) <= tol * scene[static_cast<size_t>(n - 1)]; };
    EXPECT_TRUE(within(N)) << "frame " << N << " after the cut: " << adaptedAfter[static_cast<size_t>(N - 1)] << " vs " << scene[static_cast<size_t>(N - 1)];
    // Not sooner: every frame before N that the maths puts clearly (10 %) outside the tolerance
    // is outside it (frame N − 1 may sit on the boundary).
    int checkedEarly = 0;
    for (int n = 1; n < N; ++n)
        if (std::fabs(A - B) * std::pow(1.0 - alpha, n) > 1.1 * tol * B) {
            EXPECT_FALSE(within(n)) << "converged faster than documented: frame " << n;
            ++checkedEarly;
        }
    EXPECT_GE(checkedEarly, N - 2);
    EXPECT_TRUE(within(static_cast<int>(adaptedAfter.size())));
}

// A fixed exposure ignores the luminance: --no-auto-exposure draws no exposure pass and the image
// depends on --exposure.
TEST(Exposure, NoAutoExposureUsesTheFixedExposure) {
    RenderOptions o = postOff();
    const FrameResult a = renderOne(o);
    o.exposure = 2.0f;
    const FrameResult b = renderOne(o);
    EXPECT_NE(a.stats.imageHash, b.stats.imageHash);
    for (const PassStats& p : a.stats.passes) EXPECT_NE(p.name, "exposure");
    EXPECT_EQ(a.stats.sceneLuminance, 0.0f);
}

// ---- the tone curve --------------------------------------------------------------------------

// With the white point at a pixel's exposed luminance, that pixel maps to white (luminance 1:
// its largest channel to 255); with the white point twice as high it follows
// L_d = L (1 + L / L_w²) / (1 + L).
TEST(Exposure, WhitePointLuminanceMapsToWhite) {
    RenderOptions o = postOff();
    const FrameResult probe = renderOne(o);
    // The brightest pixel whose channels are close to grey (no channel clamps at luminance 1).
    size_t best = 0;
    double bestL = -1;
    const size_t n = size_t{probe.images.width} * probe.images.height;
    for (size_t i = 0; i < n; ++i) {
        const float* p = &probe.images.hdr[i * 4];
        const double L = luminance(p);
        const double mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
        if (L > bestL && mn > 0.8 * mx) best = i, bestL = L;
    }
    ASSERT_GT(bestL, 0.05);
    o.whitePoint = static_cast<float>(bestL);
    const FrameResult white = renderOne(o);
    const uint8_t* px = &white.images.ldr[best * 4];
    EXPECT_EQ(std::max({px[0], px[1], px[2]}), 255) << "L " << bestL;
    // Below the white point: the curve's value (decoded from sRGB, within an 8-bit step's error).
    o.whitePoint = static_cast<float>(2.0 * bestL);
    const FrameResult half = renderOne(o);
    const uint8_t* q = &half.images.ldr[best * 4];
    const double L = bestL, Lw = 2.0 * bestL;
    const double Ld = L * (1 + L / (Lw * Lw)) / (1 + L);
    const double got = 0.27 * srgbDecode(q[0]) + 0.67 * srgbDecode(q[1]) + 0.06 * srgbDecode(q[2]);
    EXPECT_NEAR(got, Ld, 0.012 * std::max(Ld, 0.1)) << "L " << L;
    EXPECT_LT(std::max({q[0], q[1], q[2]}), 255);
}

// ---- the .cube parser ----------------------------------------------------------------------------

// The parser's own tests: color_lut_test.cpp. The renderer refuses a bad LUT file when it is
// created.
TEST(CubeLut, TheRendererRefusesABadFile) {
    RenderOptions o = postOff();
    o.grading = true;
    o.lutPath = writeFile("bad.cube", "LUT_3D_SIZE 2\n0 0 0\n");
    auto r = FrameRenderer::create(reducedStreet(), o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ExitCode::kBadInput);
    EXPECT_NE(r.error().message().find(o.lutPath), std::string::npos);
}

// ---- the grading pass ------------------------------------------------------------------------------

// The neutral table leaves the image unchanged within one 8-bit step; a table that swaps red and
// blue swaps them in the image (within one step: trilinear interpolation of a linear map is exact
// but for FP16 and rounding).
TEST(Grade, NeutralLutKeepsTheImageAndASwapLutSwapsChannels) {
    RenderOptions o = postOff();
    o.autoExposure = true;
    const FrameResult plain = renderOne(o);
    o.grading = true;
    const FrameResult neutral = renderOne(o);
    const test::ImageDiff d = test::compare(asImage(plain.images), asImage(neutral.images), 1);
    EXPECT_EQ(d.pixelsOver, 0u) << "max difference " << d.maxDifference;
    o.lutPath = writeFile("swap.cube", cubeText(17, [](float r, float g, float b, float* out) { out[0] = b, out[1] = g, out[2] = r; }));
    const FrameResult swapped = renderOne(o);
    uint32_t over = 0, changed = 0;
    for (size_t i = 0; i < plain.images.ldr.size(); i += 4) {
        const uint8_t* a = &plain.images.ldr[i];
        const uint8_t* b = &swapped.images.ldr[i];
        over += std::abs(a[0] - b[2]) > 1 || std::abs(a[1] - b[1]) > 1 || std::abs(a[2] - b[0]) > 1;
        changed += a[0] != b[0] || a[2] != b[2];
    }
    EXPECT_EQ(over, 0u);
    EXPECT_GT(changed, plain.images.ldr.size() / 40) << "the swap must change the image";
}

// ---- the vignette ------------------------------------------------------------------------------

TEST(Vignette, DarkensTheCornersAndLeavesTheCentre) {
    RenderOptions o = postOff();
    const FrameResult off = renderOne(o);
    o.vignette = true;
    o.vignetteStrength = 0.6f;
    const FrameResult on = renderOne(o);
    const uint32_t W = off.images.width, H = off.images.height;
    auto px = [&](const FrameResult& f, uint32_t x, uint32_t y) { return &f.images.ldr[(size_t{y} * W + x) * 4]; };
    // The centre region (inside the inner radius) is bit for bit the same.
    for (uint32_t y = H / 2 - 8; y < H / 2 + 8; ++y)
        for (uint32_t x = W / 2 - 8; x < W / 2 + 8; ++x)
            for (int c = 0; c < 4; ++c) ASSERT_EQ(px(off, x, y)[c], px(on, x, y)[c]) << x << "," << y;
    // Nowhere brighter; the corners darker.
    for (size_t i = 0; i < off.images.ldr.size(); ++i) ASSERT_LE(on.images.ldr[i], off.images.ldr[i]);
    auto cornerSum = [&](const FrameResult& f) {
        uint64_t s = 0;
        for (uint32_t y : {0u, 1u, H - 2, H - 1})
            for (uint32_t x : {0u, 1u, W - 2, W - 1})
                for (int c = 0; c < 3; ++c) s += px(f, x, y)[c];
        return s;
    };
    EXPECT_LT(cornerSum(on) * 10, cornerSum(off) * 8) << "corners at most 80 % of their brightness";
    EXPECT_EQ(on.stats.gbufferHash, off.stats.gbufferHash);
}

// ---- frame.exr, gbuffer.exr, determinism ---------------------------------------------------

// The post chain reads the G-buffer and the HDR image only: gbuffer.exr and frame.exr are the
// same with every pass on or off, frame.png is not.
TEST(PostChain, GBufferAndHdrUnchangedByPost) {
    const FrameResult off = renderOne(testing::withoutPost(smallFrame()));
    // frame.exr is the HDR post passes' output (post_fx_test.cpp checks them): held off on both
    // sides, so the HDR image compared is the one the passes after it read.
    RenderOptions all = smallFrame();
    all.motionBlur = all.dof = all.bloom = false;
    const FrameResult on = renderOne(all);
    EXPECT_EQ(on.stats.gbufferHash, off.stats.gbufferHash);
    EXPECT_EQ(on.images.hdr, off.images.hdr);
    EXPECT_NE(on.stats.imageHash, off.stats.imageHash);
    std::vector<std::string> names;
    for (const PassStats& p : on.stats.passes) names.push_back(p.name);
    const auto at = [&](const char* n) { return std::find(names.begin(), names.end(), n) - names.begin(); };
    ASSERT_LT(at("exposure"), static_cast<long>(names.size()));
    EXPECT_LT(at("resolve"), at("exposure"));
    EXPECT_LT(at("exposure"), at("tonemap"));
    EXPECT_LT(at("tonemap"), at("grade"));
    EXPECT_LT(at("grade"), at("vignette"));
}

// Three frames with the persistent adaptation surface: bit-identical for any SPU count and
// allocator, frame by frame.
TEST(PostChain, BitIdenticalOverSpusAndAllocatorsAcrossFrames) {
    std::vector<uint64_t> reference;
    struct Config {
        int spus;
        alloc::StrategyKind kind;
    } configs[] = {{1, alloc::StrategyKind::kFencedBlocks}, {6, alloc::StrategyKind::kFencedBlocks},
                   {3, alloc::StrategyKind::kRing}, {2, alloc::StrategyKind::kDoubleBuffer}};
    for (const Config& c : configs) {
        RenderOptions o = smallFrame();
        o.spus = c.spus;
        o.allocator = c.kind;
        o.adaptationRate = 20.0f;  // the adaptation visibly moves over the three frames
        auto r = FrameRenderer::create(reducedStreet(), o);
        ASSERT_TRUE(r) << r.error().message();
        std::vector<uint64_t> hashes;
        for (uint64_t f = 0; f < 3; ++f) {
            Camera cam = reducedStreet().cameras[0];
            if (f == 2) cam.world = glm::translate(cam.world, glm::vec3(0, 0, 4));
            auto fr = (*r)->render(f, cam);
            ASSERT_TRUE(fr) << fr.error().message();
            hashes.push_back(fr->stats.imageHash);
            hashes.push_back(static_cast<uint64_t>(std::bit_cast<uint32_t>(fr->stats.adaptedLuminance)));
        }
        if (reference.empty()) reference = hashes;
        EXPECT_EQ(hashes, reference) << c.spus << " SPUs, allocator " << static_cast<int>(c.kind);
    }
}

// ---- golden images ---------------------------------------------------------------------------

TEST(PostGolden, Exposure) {
    RenderOptions o = postOff();
    o.autoExposure = true;
    EXPECT_EQ(test::checkGolden("exposure", asImage(renderOne(o).images), 2), "");
}

TEST(PostGolden, Grade) {
    RenderOptions o = postOff();
    o.autoExposure = true;
    o.grading = true;
    // A warm, contrasty grade: red up, blue down, an S-curve on each channel.
    o.lutPath = writeFile("warm.cube", cubeText(17, [](float r, float g, float b, float* out) {
                              auto s = [](float x) { return x * x * (3.0f - 2.0f * x); };
                              out[0] = std::min(1.0f, s(r) * 1.1f), out[1] = s(g), out[2] = s(b) * 0.85f;
                          }));
    EXPECT_EQ(test::checkGolden("grade", asImage(renderOne(o).images), 2), "");
}

TEST(PostGolden, Vignette) {
    RenderOptions o = postOff();
    o.autoExposure = true;
    o.vignette = true;
    o.vignetteStrength = 0.6f;
    EXPECT_EQ(test::checkGolden("vignette", asImage(renderOne(o).images), 2), "");
}

}  // namespace
}  // namespace cf::render

namespace cf::render {
namespace {

// The RT0 precision measurement of docs/RENDERER.md "Post chain" (not a check: it prints figures;
// run with --gtest_also_run_disabled_tests --gtest_filter='*Rt0Precision*'). builtin:street at
// 1280 × 720, 2× MSAA, its first camera, frame 0, as `cellframe render` draws it.
TEST(Rt0Precision, DISABLED_StreetFigures) {
    auto scene = loadScene("builtin:street", 1.0f);
    ASSERT_TRUE(scene) << scene.error().message();
    RenderOptions o;
    o.sunShadowLayer = true;
    auto r = FrameRenderer::create(*scene, o);
    ASSERT_TRUE(r) << r.error().message();
    auto f = (*r)->render(0, scene->cameras[0]);
    ASSERT_TRUE(f) << f.error().message();
    const FrameImages& img = f->images;
    const size_t n = size_t{img.width} * img.height;
    constexpr double step = 4.0 / 255.0;  // one RT0 step in radiance (kAccumScale / 255)
    auto channel = [&](const char* name) -> const std::vector<float>& {
        for (const auto& c : img.gbuffer)
            if (c.name == name) return c.data;
        ADD_FAILURE() << name;
        return img.gbuffer[0].data;
    };
    const auto &ar = channel("accum.R"), &ag = channel("accum.G"), &ab = channel("accum.B");
    size_t zero = 0, below[4] = {}, saturated = 0, above1 = 0, above2 = 0, resolvedZero = 0;
    double logSum = 0, logLo = 0, logHi = 0, logZeroHalf = 0;
    for (size_t i = 0; i < n; ++i) {
        // Sample 0 of RT0 (the stored 8-bit values).
        const double L0 = 0.27 * ar[i] + 0.67 * ag[i] + 0.06 * ab[i];
        zero += ar[i] == 0 && ag[i] == 0 && ab[i] == 0;
        for (int k = 0; k < 4; ++k) below[k] += L0 < step * (1 << k);
        saturated += std::max({ar[i], ag[i], ab[i]}) >= 4.0f - 0.5 * step;
        // The resolved image (frame.exr): its log-average and the bound from one rounding of
        // half a step per channel.
        const float* p = &img.hdr[i * 4];
        const double L = std::max(luminance(p), 0.0);
        above1 += L > 1.0, above2 += L > 2.0;
        resolvedZero += L == 0.0;
        logSum += std::log(1e-4 + L);
        logLo += std::log(1e-4 + std::max(L - 0.5 * step, 0.0));
        logHi += std::log(1e-4 + L + 0.5 * step);
        logZeroHalf += std::log(1e-4 + (L == 0.0 ? 0.5 * step : L));
    }
    uint64_t lightFragments = 0;
    for (const PassStats& p : f->stats.passes)
        if (p.name == "lights" || p.name.rfind("sun cascade", 0) == 0) lightFragments += p.fragmentsShaded;
    const double N = static_cast<double>(n);
    std::printf("pixels %zu; RT0 sample 0: all channels 0 %.2f %%, luminance < 1/2/4/8 steps %.2f / %.2f / %.2f / %.2f %%, "
                "a channel saturated (4.0) %.3f %%\n",
                n, 100.0 * zero / N, 100.0 * below[0] / N, 100.0 * below[1] / N, 100.0 * below[2] / N, 100.0 * below[3] / N,
                100.0 * saturated / N);
    std::printf("resolved: luminance 0 %.2f %%, > 1.0 %.3f %%, > 2.0 %.3f %%\n", 100.0 * resolvedZero / N, 100.0 * above1 / N,
                100.0 * above2 / N);
    std::printf("log-average %.5f (RSX %.5f); one rounding (±half a step) bounds it to [%.5f, %.5f] (%.1f %% / +%.1f %%); "
                "zero pixels at half a step: %.5f (+%.1f %%)\n",
                std::exp(logSum / N), f->stats.sceneLuminance, std::exp(logLo / N), std::exp(logHi / N),
                100.0 * (std::exp(logLo / N) / std::exp(logSum / N) - 1), 100.0 * (std::exp(logHi / N) / std::exp(logSum / N) - 1),
                std::exp(logZeroHalf / N), 100.0 * (std::exp(logZeroHalf / N) / std::exp(logSum / N) - 1));
    std::printf("light and sun fragments per pixel %.2f (each an additive 8-bit write, rounded)\n", static_cast<double>(lightFragments) / N);
}

}  // namespace
}  // namespace cf::render
