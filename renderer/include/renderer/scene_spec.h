// What the command line names: a scene ("builtin:street" or a .gltf/.glb path), baked; a camera
// by name or index; an image size "WxH". Shared by `render`, `stress --workload frame` and
// `bench frame`.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "common/error.h"
#include "renderer/scene.h"

namespace cf::render {

// Loads `spec` ("builtin:street" or a .gltf/.glb path) and bakes it (the bake's disk cache is
// $XDG_CACHE_HOME/cellframe, else ~/.cache/cellframe). `detail`: builtin:street only.
Result<Scene> loadScene(const std::string& spec, float detail);
// The camera `selector` names (kUsage error for an unknown one); empty: the scene's first, else
// one framing the scene.
Result<Camera> chooseCamera(const Scene& scene, const std::string& selector);
// Parses "WxH" (kUsage error naming --size).
Result<std::pair<uint32_t, uint32_t>> parseSize(const std::string& s);

}  // namespace cf::render
