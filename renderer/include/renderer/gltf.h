// glTF 2.0 in and out of the renderer's Scene (docs/GLTF.md).
//
// loadGltf reads .gltf (JSON, external or data-URI buffers and images) and .glb through tinygltf,
// after validating everything it uses: a bad file is a cf::Error (ExitCode::kBadInput) whose
// `where` is "<file>: <field path>" (e.g. "Box.gltf: meshes[0].primitives[0].indices") and whose
// `why` is the reason ("indices[7] = 24 >= vertex count 24"). Input never crashes, hangs or
// CHECK-fails the loader. exportGltf writes a Scene back out (the inverse of the mapping).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "common/error.h"
#include "renderer/scene.h"

namespace cf::render {

// What the loader dropped or synthesised: a valid file may use glTF features the renderer has no
// use for (points and lines, animation, skins, ...). Notes are one line each, for the log.
struct GltfLoadReport {
    size_t primitivesSkipped = 0;    // points, lines, line loops and line strips (not drawable here)
    size_t stripsConverted = 0;      // triangle strips and fans turned into lists
    size_t normalsComputed = 0;      // primitives without NORMAL (flat normals, as the spec asks)
    size_t tangentsComputed = 0;     // primitives with a normal map but no TANGENT
    std::vector<std::string> notes;  // e.g. "materials[2]: occlusionTexture is ignored"
};

// Loads the default scene (or scene 0, or every root node when the file has no scenes): one
// Object per mesh-primitive instance, lights (KHR_lights_punctual; the first directional light
// becomes Scene::sun), cameras. Scene::source = path.
cf::Result<Scene> loadGltf(const std::string& path);
cf::Result<Scene> loadGltf(const std::string& path, GltfLoadReport& report);

// The camera `nameOrIndex` names: a decimal index into scene.cameras, or an exact camera name.
// Otherwise an ExitCode::kUsage error listing the cameras there are.
cf::Result<size_t> selectCamera(const Scene& scene, const std::string& nameOrIndex);

// Writes `scene` as .glb (one binary buffer) or .gltf (the same buffer embedded as a base64 data
// URI, so the export is one file), chosen by the extension; any other extension is a usage
// error. Written atomically (temporary file, then rename). Textures become PNG images in the
// buffer, lights KHR_lights_punctual (a Frankenstein light is a spot with
// extras.cellframe_type = "frankenstein"), the sun a directional light.
cf::Status exportGltf(const Scene& scene, const std::string& path);

// The material mapping between glTF's metallic-roughness and the Killzone 2 G-buffer terms,
// shared by the loader and the exporter (docs/GLTF.md "Materials").
//   specPower     = clamp(2/α² − 2, 1, 2048) with α = roughness² (Blinn-Phong ≈ GGX lobe width)
//   specIntensity = 0.04 + 0.96 · metallic    (F0 of a dielectric is 0.04; a metal's is ≈ 1)
float specPowerFromRoughness(float roughness);
float roughnessFromSpecPower(float specPower);
float specIntensityFromMetallic(float metallic);
float metallicFromSpecIntensity(float specIntensity);

// Light units: glTF gives point/spot intensity in candela and directional in lux. The renderer's
// radiance is relative (exposure adapts), so one factor for both keeps the sun/lights ratio:
//   Light::intensity = candela · kGltfLightScale,  Sun::intensity = lux · kGltfLightScale.
inline constexpr float kGltfLightScale = 1.0f;
// A light without a range gets the distance where intensity / d² falls to this (10 m at 1).
inline constexpr float kGltfLightCutoff = 0.01f;
float rangeFromIntensity(float intensity);

}  // namespace cf::render
