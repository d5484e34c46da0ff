// The work of `cellframe bench raster`, independent of who draws it: the grid scene, the light
// spheres and their parameters, the shadow map's content and the sun's constants. Both the
// emulated RSX (raster_bench.cpp) and the llvmpipe peer (raster_peer_gl.cpp) build their frames
// from these functions, so the two sides cannot drift apart.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace cf::bench::scene {

inline constexpr uint32_t kW = 1280, kH = 720;
inline const float kFovY = glm::radians(60.0f);
inline constexpr float kAspect = 16.0f / 9.0f, kNear = 0.5f, kFar = 200.0f;
inline constexpr uint32_t kShadowSize = 2048;
inline constexpr int kLayers4 = 4, kLayers17 = 17;
inline constexpr int kLights = 100;

inline glm::mat4 projection() { return glm::perspective(kFovY, kAspect, kNear, kFar); }

// Vertices as position3 + normal3 + uv2 floats (grid) or position3 (sphere); u32 indices.
struct Geometry {
    std::vector<float> vertices;
    std::vector<uint32_t> indices;
};

// One grid layer at view depth 8 + 1.5·layer (the camera looks down -z from the origin): two
// triangles of ~16 px per cell, counter-clockwise seen from the camera.
inline Geometry gridLayer(int layer) {
    const float d = 8.0f + 1.5f * static_cast<float>(layer);
    const float hh = std::tan(kFovY / 2) * d * 1.02f, hw = hh * kAspect;
    const float cellPx = std::sqrt(2.0f * 16.0f);
    const uint32_t cx = static_cast<uint32_t>(std::ceil(kW * 1.02f / cellPx)), cy = static_cast<uint32_t>(std::ceil(kH * 1.02f / cellPx));
    Geometry g;
    g.vertices.reserve(size_t{cx + 1} * (cy + 1) * 8);
    for (uint32_t j = 0; j <= cy; ++j) {
        for (uint32_t i = 0; i <= cx; ++i) {
            const float x = -hw + 2 * hw * static_cast<float>(i) / static_cast<float>(cx);
            const float y = -hh + 2 * hh * static_cast<float>(j) / static_cast<float>(cy);
            const float z = -d + 0.25f * std::sin(x * 6 / hw + static_cast<float>(layer)) * std::cos(y * 5 / hh);
            g.vertices.insert(g.vertices.end(),
                              {x, y, z, 0, 0, 1, static_cast<float>(i) / static_cast<float>(cx), static_cast<float>(j) / static_cast<float>(cy)});
        }
    }
    g.indices.reserve(size_t{cx} * cy * 6);
    for (uint32_t j = 0; j < cy; ++j) {
        for (uint32_t i = 0; i < cx; ++i) {
            const uint32_t a0 = j * (cx + 1) + i, a1 = a0 + 1, b0 = a0 + cx + 1, b1 = b0 + 1;
            g.indices.insert(g.indices.end(), {a0, a1, b1, a0, b1, b0});
        }
    }
    return g;
}

// 10 × 10 latitude/longitude unit sphere: 200 triangles, counter-clockwise seen from outside.
inline Geometry sphere() {
    constexpr int kSlices = 10, kStacks = 10;
    Geometry g;
    for (int j = 0; j <= kStacks; ++j)
        for (int i = 0; i <= kSlices; ++i) {
            const float th = 3.14159265f * static_cast<float>(j) / kStacks, ph = 6.2831853f * static_cast<float>(i) / kSlices;
            g.vertices.insert(g.vertices.end(), {std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)});
        }
    for (int j = 0; j < kStacks; ++j)
        for (int i = 0; i < kSlices; ++i) {
            const uint32_t a0 = static_cast<uint32_t>(j * (kSlices + 1) + i), a1 = a0 + 1, b0 = a0 + kSlices + 1, b1 = b0 + 1;
            g.indices.insert(g.indices.end(), {a0, b0, a1, a1, b0, b1});
        }
    return g;
}

// A point light: its sphere's model-view-projection (column-major, glm) and the fragment
// program's 8 constants {screen u, screen v, 0, radius, colour rgb, 1}.
struct Light {
    glm::mat4 mvp;
    float constants[8];
};

inline std::vector<Light> lights() {
    const glm::mat4 proj = projection();
    uint32_t seed = 12345;
    auto rnd = [&seed] {
        seed = seed * 1664525u + 1013904223u;
        return static_cast<float>(seed >> 8) / 16777216.0f;
    };
    std::vector<Light> out;
    for (int l = 0; l < kLights; ++l) {
        const float x = (rnd() * 2 - 1) * 7, y = (rnd() * 2 - 1) * 4, z = -(8.5f + rnd() * 4), r = 0.8f + rnd() * 1.2f;
        const glm::mat4 model = glm::scale(glm::translate(glm::mat4(1), glm::vec3(x, y, z)), glm::vec3(r));
        Light light;
        light.mvp = proj * model;
        const glm::vec4 clip = proj * glm::vec4(x, y, z, 1);
        const float su = clip.x / clip.w * 0.5f + 0.5f, sv = 0.5f - clip.y / clip.w * 0.5f;
        const float cr = rnd(), cg = rnd(), cb = rnd();
        const float c[8] = {su, sv, 0, r, cr, cg, cb, 1};
        for (int k = 0; k < 8; ++k) light.constants[k] = c[k];
        out.push_back(light);
    }
    return out;
}

// The shadow map's depth at texel x: a plane tilted along x, in [0.3, 0.7).
inline double shadowDepth(uint32_t x) { return 0.3 + 0.4 * x / static_cast<double>(kShadowSize); }

// The sun program's 24 constants: 0 light direction (view), 1 light colour, 2 inverse projection
// (x, y scale; z, w depth terms), 3..5 view -> shadow map rows.
inline std::vector<float> sunConstants() {
    const glm::mat4 proj = projection();
    const float ipx = 1.0f / proj[0][0], ipy = 1.0f / proj[1][1];
    // NDC z = (A·vz + B) / −vz  →  vz = −B / (zn + A)
    const float A = proj[2][2], B = proj[3][2];
    const glm::vec3 L = glm::normalize(glm::vec3(0.3f, 0.8f, 0.5f));
    return {L.x, L.y, L.z, 0, 1.0f, 0.95f, 0.9f, 1, ipx, ipy, A, -B, 0.02f, 0, 0, 0.5f, 0, 0.02f, 0, 0.5f, 0, 0, -0.005f, 0.5f};
}

// The G-buffer program's constants (RT2: specular).
inline constexpr float kGbufferConstants[4] = {0.5f, 0.25f, 0, 1};

}  // namespace cf::bench::scene
