// The sun's cascaded shadow maps (docs/RENDERER.md "The sun"; the notes' shadow section and
// ShaderX6's stable cascades): where the cascades split the view, what each map covers, and the
// transforms that render and read it.
//
// Split: the practical scheme (Zhang et al.'s parallel-split shadow maps), a blend by λ of the
// logarithmic and the uniform split of [znear, distance]:
//     z_i = λ · n · (f / n)^(i / N) + (1 − λ) · (n + (f − n) · i / N).
// Stable fit, per cascade:
//   - the map covers the minimum enclosing sphere of the cascade's slice of the view frustum; its
//     radius depends only on the lens and the split, so it does not change as the camera moves or
//     turns;
//   - the light-space axes are fixed in world space (from the sun's direction alone);
//   - the texel is the sphere's diameter over the map size rounded up to a power of two, and the
//     map's origin in light space is snapped to whole texels, so camera motion moves the map by
//     whole texels (exact in float arithmetic: multiples of a power of two) and a static caster
//     lands on the same texels;
//   - the depth range is the scene's extent along the sun, fixed for the run.
// The unstable fit (`stable = false`, for comparison) turns the light-space axes with the camera,
// fits the slice's corners tightly and does not snap: every camera move re-samples the casters,
// which is the shimmer the stable fit removes.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "renderer/scene.h"

namespace cf::render {

inline constexpr uint32_t kMaxSunCascades = 4;

struct SunSettings {
    uint32_t cascades = 4;           // 1 … kMaxSunCascades; the furthest is unshadowed
    float lambda = 0.75f;            // the split's blend: 1 = logarithmic, 0 = uniform
    float distance = 60.0f;          // the sun's shadowed distance from the camera (world units)
    bool stable = true;
    std::array<uint32_t, kMaxSunCascades> mapSize{1024, 1024, 512, 512};
};

// The cascades' split distances: count + 1 view depths from `znear` to `distance`.
std::vector<float> cascadeSplits(uint32_t count, float znear, float distance, float lambda);

// Light-space axes: right, up and forward (along the light, away from the sun).
using LightAxes = std::array<glm::vec3, 3>;

// The sun's light space, fixed in world space. `towardsSun` is a unit vector.
LightAxes sunAxes(const glm::vec3& towardsSun);

struct CascadeFit {
    float zNear = 0, zFar = 0;        // the slice's view depths
    glm::vec3 centre{0};              // the covered sphere (world); the unstable fit: its box's centre
    float radius = 0;
    float texel = 0;                  // world units per shadow-map texel
    LightAxes axes{};                 // world → light space: x = axes[0] · p, …
    glm::vec2 origin{0};              // light-space x, y of the map's texel (0, 0) corner
    float depthMin = 0, depthRange = 1;  // light-space depth of the map's 0 … 1
    uint32_t mapSize = 0;

    // World → the map's clip space (x, y in −1 … 1, z in 0 … 1 as the RSX's viewport maps it).
    glm::mat4 worldToClip() const;
};

// Fits cascade [zNear, zFar] of `camera` (camera to world; perspective with `tanHalfY` and
// `aspect`, or orthographic with half extents `xmag`, `ymag`) to a map of `mapSize` texels, the
// scene's `sceneBounds` (world) giving the depth range.
CascadeFit fitCascade(const Camera& camera, float aspect, float zNear, float zFar, const glm::vec3& towardsSun,
                      const Bounds& sceneBounds, uint32_t mapSize, bool stable);

}  // namespace cf::render
