// The generated textures of the built-in street (street.cpp): tileable, deterministic, A8R8G8B8.
#pragma once

#include <cstdint>
#include <vector>

#include "renderer/scene.h"

namespace cf::render::street {

// Indices into Scene::textures of what addStreetTextures appended.
struct StreetTextures {
    int brick, brickNormal;
    int plaster, plasterNormal;
    int concrete;
    int asphalt, asphaltNormal;
    int pavement, pavementNormal;
    int rust;
    int paint;
    int wood;
    int cloth, clothNormal;
    int glass;
    int windowLit;
    int fence;   // chain link, alpha = wire coverage
    int banner;  // torn banner, alpha = cloth coverage
};

// Appends the street's textures. `large` is the edge of the big tiling surfaces (brick, plaster,
// asphalt, pavement, 512 by default), props use half of it.
StreetTextures addStreetTextures(std::vector<Texture>& textures, uint64_t seed, uint32_t large);

}  // namespace cf::render::street
