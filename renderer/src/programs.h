// The renderer's shader programs (native C++ registered with the RSX; docs/RENDERER.md
// "Programs"), their slots and ids, and the layouts of their constants and of the G-buffer.
#pragma once

#include <cstdint>

#include "gpu_emu/programs.h"

namespace cf::render {

// Vertex program slots (NV4097_SET_TRANSFORM_PROGRAM_START).
inline constexpr uint32_t kVpGeometryStatic = 0;   // baked vertex light (attribute 4)
inline constexpr uint32_t kVpGeometryDynamic = 1;  // per-object SH
inline constexpr uint32_t kVpFullScreen = 2;       // attribute 0 = NDC xy
inline constexpr uint32_t kVpLightVolume = 3;      // attribute 0 = position, constants 0–3 = MVP
inline constexpr uint32_t kVpSunShadow = 4;        // attribute 0 = position; a cascade's map (below)
inline constexpr uint32_t kVpForwardStatic = 10;   // the transparent pass: baked vertex light (attribute 4)
inline constexpr uint32_t kVpForwardDynamic = 11;  // the transparent pass: per-object SH
// The forward pass's camera-facing quads (particles, coronas), their corners expanded on the SPU:
// attribute 0 = position xyz, 1 = colour rgba (premultiplied, RT0's scale), 2 = corner uv in
// [−1, 1] and the view depth (m); transform constants 0–3 = the rows of the matrix to clip space
// (the view-projection, or the identity for positions already in clip space). Varyings: 0 =
// colour, 1 = uv, view depth.
inline constexpr uint32_t kVpParticle = 12;
inline constexpr uint32_t kParticleVertexFloats = 10;  // position 3f, colour 4f, uv 2f, view depth 1f
inline constexpr uint32_t kParticleVertexStride = kParticleVertexFloats * 4;

// Fragment program ids (the first word of a program descriptor).
inline constexpr uint32_t kFpGBuffer = 1;
inline constexpr uint32_t kFpGBufferMasked = 2;  // alpha mask: may kill
inline constexpr uint32_t kFpSky = 3;
// The tone map (docs/RENDERER.md "Post chain"): unit 0 = the HDR image, unit 1 = the adapted
// luminance (1 × 1, RGBA16F, r) when constant 0.x is 1. Constants 0: auto exposure (1/0), key
// value a, fixed exposure, 1 / L_white²; 1: the luminance weights (the seed's 0.27, 0.67, 0.06).
// Writes sRGB-encoded colour.
inline constexpr uint32_t kFpToneMap = 10;
// The resolve into the HDR surface (unit 0 = RT0): constants 0: samples across, down, 1 / texture
// width, 1 / texture height; 1: 1 = unit 0 is set up for the quincunx convolution (one fetch), else
// every sample is fetched (nearest) and averaged. Writes linear radiance (RT0 · kAccumScale).
inline constexpr uint32_t kFpResolve = 11;
// The post chain's programs (docs/RENDERER.md "Post chain: exposure, tone map, grading, vignette").
// Log luminance: unit 0 = the HDR image (W × H); each output texel is the mean of log(δ + L) over
// its 4 × 4 block of pixels (the pixels inside the image only). Constants 0: 1 / W, 1 / H, W, H;
// 1: the luminance weights, δ. Output r = the mean rounded to FP16, g = the rest (mean − r), so
// the pair carries ~22 bits through the FP16 chain.
inline constexpr uint32_t kFpLogLuminance = 50;
// A 4 × 4 box reduction of the chain: unit 0 = the previous level (hi, lo in r, g). Each source
// texel weighs the pixels of the image it covers (edge texels of odd sizes cover fewer), so the
// 1 × 1 level is the exact mean over the image. Constants 0: 1 / source width, 1 / source height,
// source width, source height; 1: pixels per source texel across (and down), image W, H, 0.
inline constexpr uint32_t kFpLuminanceReduce = 51;
// The adaptation: unit 0 = the chain's 1 × 1 level. Writes exp(mean) (the log-average luminance)
// in rgb and constant 0.x in a: the ROP blends it into the persistent adapted luminance with
// SRC_ALPHA, ONE_MINUS_SRC_ALPHA (constant 0.x = 1 − exp(−rate · dt)).
inline constexpr uint32_t kFpAdapt = 52;
// Colour grading through a 3D LUT stored as a 2D strip (N² × N, FP16; slice b at x = b · N, r
// across it, g down): unit 0 = the LDR image, unit 1 = the strip, bilinear within a slice and
// interpolated between two slices in the program (trilinear). Constants 0: N, 1 / N², 1 / N, 0;
// 1: DOMAIN_MIN rgb, 0; 2: 1 / (DOMAIN_MAX − DOMAIN_MIN) rgb, 0.
inline constexpr uint32_t kFpGrade = 54;
// Vignette: unit 0 = the LDR image. Constants 0: strength, centre x, centre y, 1 / half diagonal;
// 1: inner radius (no darkening inside it), 0, 0, 0. Darkens in linear light.
inline constexpr uint32_t kFpVignette = 55;
// The luminance weights and δ of the log-average (the seed's equations 5 and 8).
inline constexpr float kLumR = 0.27f, kLumG = 0.67f, kLumB = 0.06f;
inline constexpr float kLogLumDelta = 1e-4f;
inline constexpr float kVignetteInner = 0.35f;
// Film grain (renderer/src/grain.h; unit 0 = the LDR image, A8R8G8B8, nearest): constants 0: the
// frame's key (low 16 bits, high 16 bits), strength steps (0 … 256), 0; 1: 1 / width, 1 / height.
inline constexpr uint32_t kFpGrain = 60;
inline constexpr uint32_t kFpLightPoint = 20;
inline constexpr uint32_t kFpLightSpot = 21;
inline constexpr uint32_t kFpLightFrankenstein = 22;  // its point part (outside the cone); the cone is a spot
inline constexpr uint32_t kFpLightSpotShadowed = 23;
inline constexpr uint32_t kFpSunMask = 24;     // kills pixels whose samples all have sun occlusion 0
inline constexpr uint32_t kFpSun = 25;         // one sun cascade, every sample lit
inline constexpr uint32_t kFpSunReduced = 26;  // one lighting equation per pixel (the closest sample)
// The transparent pass (docs/RENDERER.md "Forward pass: transparency"), two draws per object: the
// cover multiplies RT0 by 1 − coverage, the lit draw adds the object's light (premultiplied).
inline constexpr uint32_t kFpTransparentCover = 30;
inline constexpr uint32_t kFpTransparent = 31;
// The forward pass (docs/RENDERER.md "Forward pass: particles and coronas"), no constants: each
// shapes its quad's colour by the distance from the centre (uv).
//   particle: a soft disc, premultiplied (blend ONE, ONE_MINUS_SRC_ALPHA): rgb and a scaled alike
//   particle (additive): a soft disc, added (ONE, ONE); a = the added luminance / kAccumScale
//   corona: a flare (a glow and a horizontal streak) added, a = its luminance / kAccumScale
inline constexpr uint32_t kFpParticle = 70;
inline constexpr uint32_t kFpParticleAdditive = 71;
inline constexpr uint32_t kFpCorona = 72;
// Half resolution (RenderOptions::particlesHalfRes): the particles into a half-size RGBA16F target
// (premultiplied: rgb, and a = the coverage, composited over RT0), tested against the half-size
// view depth on unit 0 by the program (a fragment behind it adds nothing). Constant 0: 1 / half
// width, 1 / half height.
inline constexpr uint32_t kFpParticleHalf = 73;
inline constexpr uint32_t kFpParticleHalfAdditive = 74;
// The half-size depth: per half-size pixel the nearest view depth (m, at most kFarViewDepth) of
// its 2 × 2 pixels' samples, in r (RGBA16F). Unit 0 = the G-buffer's depth (raw, super-sampled).
//   0: samples across, down, full width, full height
//   1: the projection's [2][2], [3][2], 1 = orthographic, 0
inline constexpr uint32_t kFpParticleDepth = 75;
// The depth-aware upsample into RT0: per pixel, of the 4 nearest half-size texels the one whose
// depth is nearest the pixel's (sample 0's), its colour over RT0 (ONE, ONE_MINUS_SRC_ALPHA).
// Units 0 = G-buffer depth, 1 = half-size depth, 2 = the half-size particles. Constants 0–1 as
// kFpParticleDepth's; 2: half width, half height, 0, 0.
inline constexpr uint32_t kFpParticleComposite = 76;
inline constexpr float kFarViewDepth = 60000.0f;  // the sky's view depth in the FP16 depth
// The HDR post chain (post_programs.cpp; docs/RENDERER.md "Post chain"). Every one reads and
// writes RGBA16F images (W16_Z16_Y16_X16_FLOAT), G-buffer layers at sample 0 of each pixel.
inline constexpr uint32_t kFpMotionTileMax = 40;       // RT2 → per tile the longest motion
inline constexpr uint32_t kFpMotionNeighbourMax = 41;  // the longest over the tile's 3 × 3 neighbours
inline constexpr uint32_t kFpMotionBlur = 42;          // the reconstruction filter's gather
inline constexpr uint32_t kFpDofDownsample = 43;       // half resolution: colour, circle of confusion
inline constexpr uint32_t kFpDofBlur = 44;             // half resolution: the disc gather
inline constexpr uint32_t kFpDofComposite = 45;        // full resolution: sharp or blurred by the CoC
inline constexpr uint32_t kFpBloomBright = 46;         // half resolution: the bright pass
inline constexpr uint32_t kFpBloomDown = 47;           // the next level: a 4 × 4 tent (4 bilinear taps)
inline constexpr uint32_t kFpBloomBlur = 48;           // one axis of the 9-tap binomial (Gaussian, σ = 1.5)
inline constexpr uint32_t kFpBloomAdd = 49;            // unit 0 · k0.x + unit 1 (bilinear) · k0.y
inline constexpr uint32_t kMotionTile = 16;            // pixels per motion tile side
inline constexpr uint32_t kMotionBlurTaps = 10;
inline constexpr float kMotionBlurMinPx = 0.5f;        // a neighbourhood moving less is left as it is
inline constexpr float kDofSharpCoc = 0.5f;            // |CoC| below this (pixels): the pixel is left as it is
inline constexpr uint32_t kDofTaps = 16;
inline constexpr uint32_t kBloomLevels = 4;            // 1/2, 1/4, 1/8, 1/16
inline constexpr uint32_t kShadowMapSize = 512;  // D24S8, one per shadow-casting spot / Frankenstein light

// Fragment constants of the light programs (vec4 each). Units 0–3: depth (DEPTH24_D8, raw),
// RT1, RT2, RT3 of the G-buffer, all in the super-sampled layout, nearest, one level.
//   0: light position (view space) xyz, range     1: radiance rgb (colour · intensity), 0
//   2: cone axis (view space) xyz, cos outer      3: cos inner, 0, 0, 0
//   4–7: inverse projection rows                  8: width, height, samples across, samples down
// Shadowed programs add (unit 4 = the light's shadow map, DEPTH24_D8 with zfunc LEQUAL: PCF):
//   9–12: view space → shadow clip rows          13: shadow strength, depth bias, tap radius (uv),
//                                                    1 = every sample takes all 12 taps (reference)
inline constexpr uint32_t kLightFpConstants = 9;
inline constexpr uint32_t kShadowedLightFpConstants = 14;
inline constexpr uint32_t kPcfTaps = 12;

// Fragment constants of the sun programs (vec4 each), laid out as the lights' where they share:
//   0: direction towards the sun (view space) xyz, 0      1: radiance rgb, 0
//   2: shadowed (1/0), PCF taps, 1 = every sample takes every tap (reference), 0
//   3: the cascade's window depth range (min, max): samples outside it are not this cascade's
//      (what depth bounds reject before shading; the program's own test when they are off), 0, 0
//   4–7: inverse projection rows                          8: width, height, samples across, down
//   9–12: view space → the cascade map's clip rows        13: depth bias, tap radius (uv), 0, 0
// Unit 4: the cascade's map (DEPTH24_D8, zfunc LEQUAL: PCF). The Poisson sets hold 12, 8 or 4 taps.
inline constexpr uint32_t kSunFpConstants = 14;

// Transform constants of a sun cascade's shadow map draw (vec4 slots): 0–2 object → world rows;
// 3–5 the light-space axes (right, up, forward) with −origin.x, −origin.y, −depth min in w; 6: 1 /
// texel, 2 / map size, 1 / depth range, 0. Window x = (right · p − origin.x) / texel, computed in
// that order so whole-texel moves of the origin are exact (sun_cascades.h).
inline constexpr uint32_t kSunShadowConstants = 7;

// Transform constants of a transparent draw (vec4 slots): the geometry's layout (kCMvp …
// kCSunVisibility; the SH and world-normal rows only for dynamic objects, the previous MVP unused)
// and 3 rows object → view for positions.
inline constexpr uint32_t kCModelView = 24;
inline constexpr uint32_t kForwardConstants = 27;
// Fragment constants of the transparent programs (vec4 each); the cover program reads 0 and 1.
//   0: albedo rgb, alpha (coverage = alpha × texture alpha)
//   1: emissive rgb, has albedo texture (unit 0)
//   2: ambient rgb, uber-light count (0 … 4)
//   3: log2(spec power) / 11, spec intensity, 0, 0
//   4 + 3i: uber-light i: position (view space) xyz, range; the sun: direction towards it, range 0
//   5 + 3i: radiance rgb, cos inner           6 + 3i: cone axis (view space) xyz, cos outer
//           (a point light: cos inner −1, cos outer −2: no cone)
// The sun is scaled by the object's baked sun visibility (the vertex light's, or the probes').
inline constexpr uint32_t kMaxUberLights = 4;
inline constexpr uint32_t kTransparentFpConstants = 4 + 3 * kMaxUberLights;

// Vertex attributes of the geometry pass.
inline constexpr uint32_t kAttrPosition = 0, kAttrNormal = 1, kAttrUv = 2, kAttrTangent = 3, kAttrBaked = 4;
inline constexpr uint32_t kMeshVertexStride = 48;  // position 3f, normal 3f, uv 2f, tangent 4f

// Transform constants of a geometry draw (vec4 slots).
inline constexpr uint32_t kCMvp = 0;            // 4 rows: clip = MVP · position
inline constexpr uint32_t kCPrevMvp = 4;        // 4 rows: the previous frame's
inline constexpr uint32_t kCNormalView = 8;     // 3 rows: object → view for normals (inverse transpose)
inline constexpr uint32_t kCSh = 11;            // dynamic: 9 SH coefficients (rgb)
inline constexpr uint32_t kCNormalWorld = 20;   // dynamic: 3 rows object → world for normals
inline constexpr uint32_t kCSunVisibility = 23; // dynamic: x = baked sun visibility
inline constexpr uint32_t kStaticConstants = 11, kDynamicConstants = 24;

// Fragment constants of the G-buffer programs (vec4 each).
//   0: albedo rgb, alpha          1: emissive rgb, alpha cutoff
//   2: log2(spec power) / 11, spec intensity (both in [0, 1]), has albedo texture, has normal texture
//   3: ambient rgb, normal scale  4: viewport width/2, height/2, 0, 0
inline constexpr uint32_t kGBufferFpConstants = 5;

// The G-buffer's encodings (all four targets A8R8G8B8, as Killzone 2's).
//   RT0  light accumulation: rgb = radiance / kAccumScale, a = luminance / kAccumScale
//   RT1  view-space normal: R,G = FP16 bits of X (high, low byte), B,A = FP16 bits of Y
//   RT2  R,G = motion in pixels, 128 + 4·m (±32 px, ¼ px steps); B = log2(spec power) / 11;
//        A = spec intensity
//   RT3  rgb = sqrt(albedo) (gamma 2), a = sun occlusion (1 = sunlit, 0 = in the sun's shadow)
inline constexpr float kAccumScale = 4.0f;
inline constexpr float kMotionStepsPerPixel = 4.0f;
inline constexpr float kSpecPowerLog2Range = 11.0f;

// Registers every program above.
void registerPrograms(gpu::ProgramRegistry& registry);
void registerPostPrograms(gpu::ProgramRegistry& registry);  // the post chain's (called by registerPrograms)

// The encodings, for the host-side readers (G-buffer EXR) and the tests.
uint16_t floatToHalf(float f);
float halfToFloat(uint16_t h);

}  // namespace cf::render
