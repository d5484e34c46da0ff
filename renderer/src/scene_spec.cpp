#include "renderer/scene_spec.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "renderer/bake.h"
#include "renderer/gltf.h"
#include "renderer/street.h"

namespace cf::render {

namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

// The bake's disk cache: $XDG_CACHE_HOME/cellframe, else ~/.cache/cellframe; none when neither is set.
std::string bakeCacheDir() {
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/cellframe";
    if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/cellframe";
    return {};
}

}  // namespace

Result<std::pair<uint32_t, uint32_t>> parseSize(const std::string& s) {
    unsigned w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%u%c%u%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X'))
        return Error{"bad image size", "--size", "'" + s + "' is not WIDTHxHEIGHT (e.g. 1280x720)", ExitCode::kUsage};
    return std::pair<uint32_t, uint32_t>{w, h};
}

Result<Scene> loadScene(const std::string& spec, float detail) {
    Scene scene;
    if (spec == "builtin:street") {
        StreetOptions so;
        so.detail = detail;
        scene = buildStreet(so);
    } else if (spec.rfind("builtin:", 0) == 0) {
        return Error{"unknown built-in scene", spec, "the built-in scenes are: builtin:street", ExitCode::kUsage};
    } else {
        const std::string ext = lower(std::filesystem::path(spec).extension().string());
        if (ext != ".gltf" && ext != ".glb")
            return Error{"cannot load scene", spec, "not a .gltf or .glb file (or builtin:street)"};
        auto r = loadGltf(spec);
        if (!r) return r.error();
        scene = std::move(*r);
    }
    BakeOptions bo;
    bo.cacheDir = bakeCacheDir();
    bake(scene, bo);
    return scene;
}

Result<Camera> chooseCamera(const Scene& scene, const std::string& selector) {
    if (!selector.empty()) {
        auto i = selectCamera(scene, selector);
        if (!i) return i.error();
        return scene.cameras[*i];
    }
    if (!scene.cameras.empty()) return scene.cameras.front();
    return framingCamera(scene);
}

}  // namespace cf::render
