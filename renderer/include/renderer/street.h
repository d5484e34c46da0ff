// The built-in level, `builtin:street`: a generated war-torn street in the style of Killzone 2's
// Helghan cities (docs/STREET.md) — facades with recessed windows, arcades, balconies, rubble,
// barricades, moving drones and a patrolling vehicle, 100+ point lights, 20+ spots and two
// Frankenstein muzzle flashes, under a low evening sun.
//
// The level is a pure function of the options: same bits on every run and every machine (its own
// integer RNG and trigonometry, no unordered containers).
#pragma once

#include <cstdint>

#include "renderer/scene.h"

namespace cf::render {

struct StreetOptions {
    // Tessellation and scatter density. 1 is the full level (200k–300k triangles); smaller values
    // coarsen the grids and thin the rubble for quick tests (the layout, lights and cameras stay
    // the same). Clamped to [0.1, 4].
    float detail = 1.0f;
    uint64_t seed = 0x4B5A'3220'0902'2009ull;  // layout, props, textures
    uint32_t textureSize = 512;                // edge of the large tiling textures; props use half
};

// Builds the level. Cameras: 0 "street" (eye height, looking down the street), 1 "overview",
// 2 "alley". Not baked: call bake() (bake.h) before rendering.
Scene buildStreet(const StreetOptions& options = {});

}  // namespace cf::render
