// The load-time bake (docs/STREET.md "The bake"): what Killzone 2 kept in lightmaps and probe SH.
//
// Static objects get one vec4 per mesh vertex in Object::bakedVertexLight: rgb = indirect
// irradiance from the sky and the bounce, a = sun visibility in [0, 1] (the pre-rendered sun
// shadow the frame writes as RT3's sun occlusion and mins with the real-time cascades). Dynamic
// objects get Object::sh and Object::sunVisibility from a probe grid (Scene::probes) baked the
// same way, sampled at the object's centre at frame 0; the frame re-samples the grid for each
// dynamic object every frame where it is then (Scene::probeLight).
//
// Visibility comes from orthographic depth maps of the static geometry, rasterized on the CPU:
// one from the sun, and one per direction of a Fibonacci set over the upper hemisphere. The
// result depends only on the scene and the options, never on the thread count.
#pragma once

#include <cstdint>
#include <string>

#include "renderer/scene.h"

namespace cf::render {

struct BakeOptions {
    unsigned threads = 0;          // 0 = std::thread::hardware_concurrency()
    uint32_t sunMapSize = 2048;    // the sun map holds about sunMapSize² texels, square texels
    uint32_t skyMapSize = 512;     // each sky direction's map holds about skyMapSize² texels
    uint32_t skyDirections = 48;   // over the upper hemisphere
    int sunPcfRadius = 1;          // PCF kernel (2r + 1)² taps on the sun map
    float probeSpacing = 4.0f;     // metres between probes (at most 64 per axis)
    std::string cacheDir;          // empty: no disk cache
};

struct BakeStats {
    size_t staticObjects = 0;
    size_t dynamicObjects = 0;
    size_t verticesBaked = 0;  // static object vertices (instances count separately)
    size_t probes = 0;
    double milliseconds = 0.0;
    bool cacheHit = false;
    bool cacheWritten = false;
    uint64_t key = 0;          // hash of everything the bake depends on
    std::string cacheFile;     // when cacheDir is set
};

// Hash of everything bake() reads (static geometry, transforms, dynamic objects' motion,
// materials' alpha masks, sun, sky and ground colours, the options that change the result): the
// disk cache's key.
uint64_t bakeKey(const Scene& scene, const BakeOptions& options = {});

// Bakes `scene` in place. With options.cacheDir set, a valid `<cacheDir>/bake-<key>.bin` is
// loaded instead of baking; a missing, short, corrupt or mismatching file is ignored and
// rewritten (temp file + rename). Failing to write the cache is not an error.
BakeStats bake(Scene& scene, const BakeOptions& options = {});

}  // namespace cf::render
