// A scene as the renderer draws it: meshes, materials, textures, instances, lights, cameras, the
// sun, and the baked indirect light. Filled by the built-in level (street.h) or the glTF loader
// (gltf.h), then baked (bake.h); the frame (frame.h) only reads it.
//
// Conventions: world space is right-handed, +Y up, metres. A camera looks down its −Z (glTF).
// Colours are linear RGB. Texture row 0 is the top of the image (glTF's UV origin is the top-left,
// so uv (0, 0) samples texel (0, 0)).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace cf::render {

struct Bounds {
    glm::vec3 min{std::numeric_limits<float>::infinity()};
    glm::vec3 max{-std::numeric_limits<float>::infinity()};

    bool empty() const { return !(min.x <= max.x && min.y <= max.y && min.z <= max.z); }
    void extend(const glm::vec3& p) { min = glm::min(min, p), max = glm::max(max, p); }
    void extend(const Bounds& b) {
        if (!b.empty()) extend(b.min), extend(b.max);
    }
    glm::vec3 center() const { return (min + max) * 0.5f; }
    float radius() const { return empty() ? 0.0f : glm::length(max - min) * 0.5f; }
    // The bounds of this box transformed by `m` (the eight corners).
    Bounds transformed(const glm::mat4& m) const;
};

// A2D texture, A8R8G8B8 texels (0xAARRGGBB), level 0 only: the renderer builds the mip chain when
// it uploads it. `srgb` marks colour data (albedo, emissive) stored with the sRGB curve; data
// textures (normal maps) are linear.
struct Texture {
    std::string name;
    uint32_t width = 0, height = 0;
    std::vector<uint32_t> texels;  // width * height, row-major, row 0 at the top
    bool srgb = true;
};

// The Killzone 2 material terms the G-buffer stores (docs/RENDERER.md "Materials").
struct Material {
    std::string name;
    glm::vec3 albedo{1.0f};      // linear base colour factor (times the albedo texture)
    float alpha = 1.0f;          // with alphaMask or blend: coverage = alpha × texture alpha
    int albedoTexture = -1;      // index into Scene::textures, -1 = none
    int normalTexture = -1;      // tangent-space normal map, -1 = none (needs Mesh::tangents)
    float normalScale = 1.0f;
    float specPower = 32.0f;     // Blinn-Phong exponent, [1, 2048]
    float specIntensity = 0.5f;  // [0, 1]
    glm::vec3 emissive{0.0f};    // linear radiance, added into RT0
    bool alphaMask = false;
    float alphaCutoff = 0.5f;
    bool doubleSided = false;
    // Transparent (glTF alphaMode BLEND): not in the G-buffer; drawn after the lights in the
    // forward pass's transparent pass, sorted back to front and blended over RT0 with its
    // coverage (docs/RENDERER.md "Forward pass: transparency").
    bool blend = false;
};

// One draw's worth of geometry: an indexed triangle list with one material.
struct Mesh {
    std::string name;
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;    // one per position (unit length)
    std::vector<glm::vec2> uvs;        // empty, or one per position
    std::vector<glm::vec4> tangents;   // empty, or one per position (xyz unit, w = ±1 bitangent sign)
    std::vector<uint32_t> indices;     // triangle list, every index < positions.size()
    int material = 0;                  // index into Scene::materials
    Bounds bounds;                     // of positions, object space

    size_t triangleCount() const { return indices.size() / 3; }
    void computeBounds();
};

// Spherical harmonics, order 2 (9 coefficients per colour channel) of incoming radiance.
using SH9 = std::array<glm::vec3, 9>;

// How a dynamic object moves: world(t) = translate(amplitude · sin(2π·frequency·t + phase)) ·
// base · rotate(spin · t, spinAxis). Static objects ignore it.
struct Motion {
    glm::vec3 amplitude{0.0f};
    float frequency = 0.0f;   // Hz
    float phase = 0.0f;       // radians
    glm::vec3 spinAxis{0.0f, 1.0f, 0.0f};
    float spin = 0.0f;        // radians per second
};

// An instance of a mesh in the world.
struct Object {
    std::string name;
    int mesh = 0;                 // index into Scene::meshes
    glm::mat4 world{1.0f};        // object to world at t = 0
    bool dynamic = false;         // moves (Motion); lit by a per-object SH, not by baked vertex light
    Motion motion;
    bool castsShadows = true;
    // Shadow-caster culling thresholds (DESIGN.md "The frame" 1): the object is skipped as a
    // caster when its angular size on screen, or in the shadow map, is below these (radians).
    float minScreenSize = 0.002f;
    float minShadowMapSize = 0.002f;
    // The sun is baked into its light map (distant objects, static only; the notes): the bake adds
    // the sun's diffuse light at its baked visibility to the vertex light and writes 0 sun
    // occlusion, so the real-time sun (mask, cascades) skips it. Lightning does not flash it.
    bool sunBaked = false;

    // Baked at load (bake.h). Static objects: one per vertex of the mesh, rgb = indirect
    // irradiance (linear; with the sun's direct light when `sunBaked`), a = sun visibility in
    // [0, 1] (0 when `sunBaked`). Dynamic objects: empty, and `sh` holds
    // the object's irradiance SH from the probe grid at its frame-0 position; the renderer
    // re-samples the grid every frame where the object is then (Scene::probeLight).
    std::vector<glm::vec4> bakedVertexLight;
    SH9 sh{};
    float sunVisibility = 1.0f;   // dynamic objects: baked sun visibility at the object's centre
};

enum class LightType : uint8_t { kPoint, kSpot, kFrankenstein };
const char* lightTypeName(LightType t);

struct Light {
    std::string name;
    LightType type = LightType::kPoint;
    glm::vec3 position{0.0f};
    glm::vec3 direction{0.0f, 0.0f, -1.0f};  // spot / Frankenstein cone axis (world, unit)
    glm::vec3 color{1.0f};                   // linear
    float intensity = 1.0f;                  // radiance scale at 1 m (falls to 0 at range)
    float range = 10.0f;                     // radius of the light's volume (m)
    float innerCone = 0.3f, outerCone = 0.5f;  // half-angles (radians), spot and Frankenstein
    bool castsShadows = false;
    // Below this angular size (fraction of the camera's diagonal FOV) the light runs unshadowed
    // and its shadow map is skipped; shadows fade out over [minShadowSize, 2 · minShadowSize].
    float minShadowSize = 0.05f;
    float casterBias = 1.0f;   // scales the casters' thresholds (< 1 includes more casters)
    float depthBias = 0.002f;  // shadow-map compare bias (window depth)
    // A corona (flare) at the light (docs/RENDERER.md "Forward pass: particles and coronas"):
    // drawn where an occlusion query over a small quad at the light passes, its radius in metres.
    bool corona = false;
    float coronaSize = 0.8f;
};

// A particle emitter (docs/RENDERER.md "Forward pass: particles and coronas"). Its particles are
// a closed-form function of (seed, scene time): particle k is born at k / rate and lives
// `lifetime` seconds, its random terms hashed from (seed, k) — the emitter has always been
// running, so a frame at time t shows the same particles however it was reached.
enum class EmitterKind : uint8_t { kSmoke, kSparks, kDust };
const char* emitterKindName(EmitterKind k);

struct Emitter {
    std::string name;
    EmitterKind kind = EmitterKind::kSmoke;
    glm::vec3 position{0.0f};   // the source (smoke, sparks) or the centre of the volume (dust)
    glm::vec3 extent{0.2f};     // half size of the box particles are born in
    glm::vec3 velocity{0.0f, 1.0f, 0.0f};  // mean velocity at birth (m/s)
    float spread = 0.3f;        // random velocity at birth, each axis in ±spread (m/s)
    float rate = 20.0f;         // particles born per second
    float lifetime = 3.0f;      // seconds
    float size = 0.3f;          // radius at birth (m)
    float growth = 0.0f;        // radius growth (m/s)
    glm::vec3 color{0.5f};      // smoke, dust: albedo (lit); sparks: emitted radiance
    float opacity = 0.5f;       // peak coverage of one particle (smoke, dust)
    uint64_t seed = 1;
};

struct Camera {
    std::string name;
    glm::mat4 world{1.0f};     // camera to world; the camera looks down its −Z, +Y up
    bool perspective = true;
    float yfov = 0.9f;         // radians (perspective)
    float aspect = 0.0f;       // 0 = the viewport's
    float znear = 0.1f;
    float zfar = 0.0f;         // 0 = infinite far plane (perspective); orthographic needs one
    float xmag = 1.0f, ymag = 1.0f;  // orthographic half extents
};

// A lightning flash: the sun's intensity times 1 + peak · e^(−(t − start) / (duration / 4)) from
// `start` to `start + duration` (scene seconds) — the notes light lightning with the sun.
struct SunFlash {
    double start = 0, duration = 0.2;
    float peak = 4.0f;
};

struct Sun {
    glm::vec3 direction = glm::normalize(glm::vec3(0.4f, 0.8f, 0.3f));  // towards the sun (world, unit)
    glm::vec3 color{1.0f, 0.95f, 0.85f};
    float intensity = 3.0f;
    std::vector<SunFlash> flashes;  // the scene's lightning sequence (played with RenderOptions::lightning)

    // The intensity at scene time `t`, with the flashes when `lightning`.
    float intensityAt(double t, bool lightning) const {
        float m = 1.0f;
        if (lightning)
            for (const SunFlash& f : flashes)
                if (t >= f.start && t < f.start + f.duration && f.duration > 0)
                    m += f.peak * static_cast<float>(std::exp(-(t - f.start) / (f.duration / 4.0)));
        return intensity * m;
    }
};

// Baked irradiance probes for dynamic objects: a regular grid over `bounds`.
struct ProbeGrid {
    Bounds bounds;
    glm::ivec3 dims{0};
    std::vector<SH9> sh;          // dims.x * dims.y * dims.z, x fastest
    std::vector<float> sunVisibility;  // same layout
    // Trilinear blend of the 8 nearest probes at `p` (clamped to the grid); zero SH when empty.
    SH9 sample(const glm::vec3& p, float* sunVisibility = nullptr) const;
};

struct Scene {
    std::string source;  // "builtin:street" or the file's path
    std::vector<Texture> textures;
    std::vector<Material> materials;
    std::vector<Mesh> meshes;
    std::vector<Object> objects;
    std::vector<Light> lights;
    std::vector<Emitter> emitters;
    std::vector<Camera> cameras;
    Sun sun;
    glm::vec3 skyColor{0.35f, 0.42f, 0.55f};     // sky radiance for the bake
    glm::vec3 groundColor{0.12f, 0.11f, 0.10f};  // bounce radiance from below for the bake
    glm::vec3 ambient{0.02f};                    // constant term added into RT0
    ProbeGrid probes;

    Bounds worldBounds() const;
    // Object `i`'s object-to-world transform at time t (seconds).
    glm::mat4 objectWorld(size_t i, double t) const;
    // A dynamic object's light with the object at `world` (objectWorld(i, t)): the probe grid's
    // blend at the centre of its bounds there, and (into *sunVisibility) the grid's baked sun
    // visibility there. A scene without a probe grid (not baked) gives the object's own
    // `sh` and `sunVisibility`.
    SH9 probeLight(size_t i, const glm::mat4& world, float* sunVisibility = nullptr) const;
    size_t triangleCount() const;
    // Object `i` is drawn in the forward pass (its mesh's material blends), not the G-buffer.
    bool transparent(size_t i) const;
};

// Irradiance from SH radiance in direction n (Ramamoorthi & Hanrahan's cosine convolution).
glm::vec3 shIrradiance(const SH9& sh, const glm::vec3& n);
// Adds radiance `c` arriving from unit direction `d`, weighted by `w`, to `sh`.
void shAddRadiance(SH9& sh, const glm::vec3& d, const glm::vec3& c, float w);

// A camera that frames the scene's bounds from the front-above, for files without one.
Camera framingCamera(const Scene& scene);

}  // namespace cf::render
