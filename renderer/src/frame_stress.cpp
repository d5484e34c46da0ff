#include "renderer/frame_stress.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace cf::render {

namespace {

// Names the layers of `b` that differ from `a` and the rectangle they differ over.
std::string describeDifference(uint64_t frame, const FrameImages& a, const FrameImages& b) {
    std::string layers;
    uint32_t x0 = ~0u, y0 = ~0u, x1 = 0, y1 = 0;
    uint64_t pixels = 0;
    auto note = [&](uint32_t x, uint32_t y) {
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    };
    for (size_t c = 0; c < a.gbuffer.size() && c < b.gbuffer.size(); ++c) {
        uint64_t n = 0;
        for (size_t i = 0; i < a.gbuffer[c].data.size(); ++i)
            if (a.gbuffer[c].data[i] != b.gbuffer[c].data[i]) {
                ++n;
                note(static_cast<uint32_t>(i % a.width), static_cast<uint32_t>(i / a.width));
            }
        if (n) layers += (layers.empty() ? "" : ", ") + a.gbuffer[c].name;
        pixels = std::max(pixels, n);
    }
    uint64_t ldr = 0;
    for (size_t i = 0; i + 3 < a.ldr.size(); i += 4)
        if (std::equal(a.ldr.begin() + static_cast<long>(i), a.ldr.begin() + static_cast<long>(i + 4), b.ldr.begin() + static_cast<long>(i)) == false) {
            ++ldr;
            note(static_cast<uint32_t>(i / 4 % a.width), static_cast<uint32_t>(i / 4 / a.width));
        }
    if (ldr) layers += std::string(layers.empty() ? "" : ", ") + "frame.png";
    char buf[256];
    std::snprintf(buf, sizeof buf, "frame %llu differs from frame 0 in %s over %llu pixels, x %u-%u, y %u-%u",
                  static_cast<unsigned long long>(frame), layers.empty() ? "samples other than 0 (hash only)" : layers.c_str(),
                  static_cast<unsigned long long>(std::max(pixels, ldr)), x0 == ~0u ? 0 : x0, x1, y0 == ~0u ? 0 : y0, y1);
    return buf;
}

}  // namespace

FrameStressResult runFrameStress(const Scene& scene, const Camera& camera, const FrameStressOptions& o) {
    FrameStressResult r;
    RenderOptions ro = o.render;
    ro.checkReuse = true;
    ro.noise.seed = o.seed;
    ro.noise.maxJobDelayUs = o.maxJobDelayUs;
    ro.noise.maxRsxDelayUs = o.maxRsxDelayUs;
    ro.noise.rsxDelayEvery = 4;
    const auto t0 = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    auto renderer = FrameRenderer::create(scene, ro);
    if (!renderer) {
        r.failed = true;
        r.error = renderer.error();
        return r;
    }
    FrameImages first;
    for (uint64_t f = 0;; ++f) {
        if (o.maxFrames ? f >= o.maxFrames : (f > 0 && elapsed() >= o.seconds)) break;
        // Always scene time 0: every frame renders the same picture.
        auto fr = (*renderer)->render(0, camera, true);
        if (!fr) {
            r.failed = true;
            r.error = fr.error();
            break;
        }
        const FrameStats& st = fr->stats;
        ++r.frames;
        r.claimsChecked = st.reuseClaimsChecked;
        r.readsChecked = st.reuseReadsChecked;
        r.violations = st.reuseViolations;
        r.blocksClaimed = st.allocClaims;
        r.blocksReused = st.allocReuses;
        if (f == 0) {
            r.firstImageHash = st.imageHash;
            r.firstGbufferHash = st.gbufferHash;
            first = std::move(fr->images);
        } else if (st.imageHash != r.firstImageHash || st.gbufferHash != r.firstGbufferHash) {
            if (r.differingFrames++ == 0) r.firstDifference = describeDifference(f, first, fr->images);
        }
    }
    if (r.failed && r.error.code == ExitCode::kCheckFailed && r.firstViolation.empty()) r.firstViolation = r.error.why;
    r.seconds = elapsed();
    return r;
}

}  // namespace cf::render
