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

// Fragment program ids (the first word of a program descriptor).
inline constexpr uint32_t kFpGBuffer = 1;
inline constexpr uint32_t kFpGBufferMasked = 2;  // alpha mask: may kill
inline constexpr uint32_t kFpSky = 3;
inline constexpr uint32_t kFpToneMap = 10;
// The resolve into the HDR surface (unit 0 = RT0): constants 0: samples across, down, 1 / texture
// width, 1 / texture height; 1: 1 = unit 0 is set up for the quincunx convolution (one fetch), else
// every sample is fetched (nearest) and averaged. Writes linear radiance (RT0 · kAccumScale).
inline constexpr uint32_t kFpResolve = 11;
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

// The encodings, for the host-side readers (G-buffer EXR) and the tests.
uint16_t floatToHalf(float f);
float halfToFloat(uint16_t h);

}  // namespace cf::render
