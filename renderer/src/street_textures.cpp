// Procedural, tileable textures for the built-in street. Colours are chosen directly in sRGB (the
// albedo textures are marked srgb), so no gamma curve (libm pow) is needed; normal maps come from
// height fields by central differences. Everything is a function of the seed alone.
#include "street_textures.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "street_mesh.h"

namespace cf::render::street {
namespace {

float fract(float x) { return x - std::floor(x); }
float smooth(float t) { return t * t * (3.0f - 2.0f * t); }
float saturate(float x) { return std::clamp(x, 0.0f, 1.0f); }

// Tileable fractal value noise over the unit square: lattice tables per octave (period doubling
// from `basePeriod`), so a sample costs four table reads per octave and no hashing.
class Fbm {
public:
    Fbm(uint64_t seed, int basePeriod, int octaves) {
        for (int o = 0; o < octaves; ++o) {
            const int period = basePeriod << o;
            std::vector<float> lattice(static_cast<size_t>(period * period));
            for (int y = 0; y < period; ++y)
                for (int x = 0; x < period; ++x)
                    lattice[static_cast<size_t>(y * period + x)] =
                        hashUnit(seed, static_cast<uint64_t>(o), static_cast<uint64_t>(y * period + x));
            m_octaves.push_back({period, 0.0f, std::move(lattice)});
        }
        // Amplitudes halve per octave.
        float total = 0.0f, amplitude = 1.0f;
        for (Octave& o : m_octaves) o.amplitude = amplitude, total += amplitude, amplitude *= 0.5f;
        for (Octave& o : m_octaves) o.amplitude /= total;
    }
    // In [0, 1], mean 0.5.
    float at(float u, float v) const {
        const float fu = fract(u), fv = fract(v);
        float sum = 0.0f;
        for (const Octave& o : m_octaves) sum += o.amplitude * o.sample(fu, fv);
        return sum;
    }

private:
    struct Octave {
        int period;
        float amplitude;  // normalised so the octaves sum to 1
        std::vector<float> lattice;
        // u, v in [0, 1).
        float sample(float u, float v) const {
            const float x = u * static_cast<float>(period), y = v * static_cast<float>(period);
            const int x0 = std::min(static_cast<int>(x), period - 1), y0 = std::min(static_cast<int>(y), period - 1);
            const int x1 = x0 + 1 == period ? 0 : x0 + 1, y1 = y0 + 1 == period ? 0 : y0 + 1;
            const float fx = smooth(x - static_cast<float>(x0)), fy = smooth(y - static_cast<float>(y0));
            const float* r0 = &lattice[static_cast<size_t>(y0 * period)];
            const float* r1 = &lattice[static_cast<size_t>(y1 * period)];
            const float a = r0[x0] + (r0[x1] - r0[x0]) * fx;
            const float b = r1[x0] + (r1[x1] - r1[x0]) * fx;
            return a + (b - a) * fy;
        }
    };
    std::vector<Octave> m_octaves;
};

uint32_t pack(const glm::vec3& srgb, float alpha = 1.0f) {
    const auto byte = [](float v) { return static_cast<uint32_t>(saturate(v) * 255.0f + 0.5f); };
    return byte(alpha) << 24 | byte(srgb.r) << 16 | byte(srgb.g) << 8 | byte(srgb.b);
}

// A float field of one texture's size, wrapping at the edges.
struct Field {
    uint32_t size;
    std::vector<float> v;
    explicit Field(uint32_t s, float init = 0.0f) : size(s), v(static_cast<size_t>(s) * s, init) {}
    float& at(int x, int y) {
        const int s = static_cast<int>(size);
        return v[static_cast<size_t>(((y % s + s) % s) * s + ((x % s + s) % s))];
    }
    float at(int x, int y) const { return const_cast<Field*>(this)->at(x, y); }
};

// Cracks: random walks stamped into `mask` (1 on the crack), wrapping so the texture still tiles.
void drawCracks(Field& mask, Rng& rng, int count, int steps, float width) {
    const float s = static_cast<float>(mask.size);
    for (int c = 0; c < count; ++c) {
        glm::vec2 p(rng.unit() * s, rng.unit() * s);
        float angle = rng.range(0.0f, 2.0f * kPi);
        float w = width * rng.range(0.6f, 1.2f);
        for (int i = 0; i < steps; ++i) {
            angle += rng.range(-0.5f, 0.5f);
            p += glm::vec2(detCos(angle), detSin(angle)) * 1.5f;
            w = std::max(0.6f, w * 0.995f);
            const int r = static_cast<int>(std::ceil(w));
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) {
                    const float d2 = static_cast<float>(dx * dx + dy * dy);
                    if (d2 <= w * w) {
                        float& m = mask.at(static_cast<int>(p.x) + dx, static_cast<int>(p.y) + dy);
                        m = std::max(m, 1.0f - d2 / (w * w + 1.0f));
                    }
                }
            if (rng.chance(0.02f)) angle += rng.range(-1.2f, 1.2f);  // a kink or a branch-like turn
        }
    }
}

// Tangent-space normal map from a height field (height in texels of slope per unit), glTF
// convention: +X along +u, +Y "up" in the image (decreasing row), +Z out of the surface.
Texture normalMap(std::string name, const Field& h, float strength) {
    Texture t{std::move(name), h.size, h.size, std::vector<uint32_t>(h.v.size()), false};
    for (int y = 0; y < static_cast<int>(h.size); ++y)
        for (int x = 0; x < static_cast<int>(h.size); ++x) {
            const float dx = (h.at(x + 1, y) - h.at(x - 1, y)) * 0.5f * strength;
            const float dUp = (h.at(x, y - 1) - h.at(x, y + 1)) * 0.5f * strength;
            const glm::vec3 n = glm::normalize(glm::vec3(-dx, -dUp, 1.0f));
            t.texels[static_cast<size_t>(y) * h.size + static_cast<size_t>(x)] = pack(n * 0.5f + 0.5f);
        }
    return t;
}

// Fills a texture by calling `texel(u, v, x, y)` for every texel centre.
template <typename TexelFn>
Texture paint(std::string name, uint32_t size, const TexelFn& texel) {
    Texture t{std::move(name), size, size, std::vector<uint32_t>(static_cast<size_t>(size) * size), true};
    const float inv = 1.0f / static_cast<float>(size);
    for (uint32_t y = 0; y < size; ++y)
        for (uint32_t x = 0; x < size; ++x)
            t.texels[static_cast<size_t>(y) * size + x] =
                texel((static_cast<float>(x) + 0.5f) * inv, (static_cast<float>(y) + 0.5f) * inv, static_cast<int>(x),
                      static_cast<int>(y));
    return t;
}

glm::vec3 mix(const glm::vec3& a, const glm::vec3& b, float t) { return a + (b - a) * t; }

}  // namespace

StreetTextures addStreetTextures(std::vector<Texture>& textures, uint64_t seed, uint32_t large) {
    StreetTextures ids{};
    const uint32_t small = std::max(large / 2, 16u);
    const auto add = [&](Texture t) {
        textures.push_back(std::move(t));
        return static_cast<int>(textures.size() - 1);
    };
    uint64_t stream = 0;
    const auto rngFor = [&]() { return Rng(hashInts(seed, 0x7E47u, ++stream)); };
    const auto fbmFor = [&](int period, int octaves) { return Fbm(hashInts(seed, 0xF8Bu, ++stream), period, octaves); };

    {  // Brick: 8 bricks × 24 courses per tile (the tile spans 2 m), running bond, soot and grime.
        const Fbm grime = fbmFor(4, 5), speck = fbmFor(64, 2);
        Field height(large);
        const uint64_t brickSeed = hashInts(seed, 0xB21C);
        ids.brick = add(paint("street_brick", large, [&](float u, float v, int x, int y) {
            const int course = static_cast<int>(v * 24.0f);
            const float bu = u * 8.0f + ((course & 1) ? 0.5f : 0.0f);
            const int brick = static_cast<int>(std::floor(bu)) & 7;
            const float fu = fract(bu), fv = fract(v * 24.0f);
            const float edge = std::min(std::min(fu, 1.0f - fu) * 4.0f, std::min(fv, 1.0f - fv));
            const bool mortar = fu < 0.05f || fv < 0.12f;
            const float g = grime.at(u, v), s = speck.at(u, v);
            const float tone = hashUnit(brickSeed, static_cast<uint64_t>(course), static_cast<uint64_t>(brick));
            glm::vec3 c = mortar ? glm::vec3(0.50f, 0.48f, 0.44f)
                                 : mix(glm::vec3(0.46f, 0.28f, 0.21f), glm::vec3(0.36f, 0.30f, 0.27f), tone);
            if (!mortar && tone > 0.9f) c = glm::vec3(0.25f, 0.20f, 0.18f);  // burnt bricks
            c *= 0.75f + 0.5f * s;
            c *= 0.55f + 0.6f * saturate(g * 1.4f - 0.2f);  // soot
            height.at(x, y) = mortar ? 0.2f * s : 0.6f + 0.4f * saturate(edge * 6.0f) + 0.15f * s;
            return pack(c);
        }));
        ids.brickNormal = add(normalMap("street_brick_n", height, 3.0f));
    }
    {  // Plaster: blotchy render with stains, rain streaks and fine cracks.
        const Fbm blotch = fbmFor(4, 6), streak = fbmFor(16, 3), fine = fbmFor(64, 2);
        Field cracks(large), height(large);
        Rng rng = rngFor();
        drawCracks(cracks, rng, 10, static_cast<int>(large / 2), 1.0f);
        ids.plaster = add(paint("street_plaster", large, [&](float u, float v, int x, int y) {
            const float b = blotch.at(u, v), st = streak.at(u, v * 0.125f), f = fine.at(u, v);
            glm::vec3 c = mix(glm::vec3(0.60f, 0.56f, 0.50f), glm::vec3(0.50f, 0.47f, 0.43f), b);
            c *= 0.8f + 0.35f * f;
            c *= 1.0f - 0.35f * saturate((st - 0.55f) * 5.0f);  // streaks of run-off
            c *= 1.0f - 0.6f * cracks.at(x, y);
            height.at(x, y) = 0.5f * b + 0.3f * f - 0.8f * cracks.at(x, y);
            return pack(c);
        }));
        ids.plasterNormal = add(normalMap("street_plaster_n", height, 2.0f));
    }
    {  // Concrete: formwork panels, pores, water stains.
        const Fbm tone = fbmFor(4, 5), pores = fbmFor(128, 1);
        ids.concrete = add(paint("street_concrete", small, [&](float u, float v, int, int) {
            glm::vec3 c = glm::vec3(0.50f, 0.50f, 0.48f) * (0.75f + 0.45f * tone.at(u, v));
            if (pores.at(u, v) > 0.8f) c *= 0.6f;
            if (fract(u * 2.0f) < 0.01f || fract(v * 2.0f) < 0.01f) c *= 0.7f;  // panel seams
            return pack(c);
        }));
    }
    {  // Asphalt: aggregate, worn patches, cracks (depressed in the normal map).
        const Fbm wear = fbmFor(4, 5), aggregate = fbmFor(128, 2);
        Field cracks(large), height(large);
        Rng rng = rngFor();
        drawCracks(cracks, rng, 14, static_cast<int>(large * 3 / 4), 1.6f);
        ids.asphalt = add(paint("street_asphalt", large, [&](float u, float v, int x, int y) {
            const float a = aggregate.at(u, v), w = wear.at(u, v);
            glm::vec3 c = glm::vec3(0.20f, 0.20f, 0.21f) * (0.6f + 0.8f * a);
            c = mix(c, glm::vec3(0.30f, 0.29f, 0.27f), saturate((w - 0.6f) * 3.0f));  // dusty, worn
            c *= 1.0f - 0.7f * cracks.at(x, y);
            height.at(x, y) = 0.6f * a - 1.5f * cracks.at(x, y);
            return pack(c);
        }));
        ids.asphaltNormal = add(normalMap("street_asphalt_n", height, 2.0f));
    }
    {  // Pavement: 4 × 4 slabs per tile, grout, per-slab tone, some cracked slabs.
        const Fbm dirt = fbmFor(4, 5), grain = fbmFor(64, 2);
        Field cracks(large), height(large);
        Rng rng = rngFor();
        drawCracks(cracks, rng, 6, static_cast<int>(large / 3), 1.0f);
        const uint64_t slabSeed = hashInts(seed, 0x51AB);
        ids.pavement = add(paint("street_pavement", large, [&](float u, float v, int x, int y) {
            const float su = u * 4.0f, sv = v * 4.0f;
            const float fu = fract(su), fv = fract(sv);
            const float edge = std::min(std::min(fu, 1.0f - fu), std::min(fv, 1.0f - fv));
            const float tone = hashUnit(slabSeed, static_cast<uint64_t>(su), static_cast<uint64_t>(sv));
            const bool grout = edge < 0.02f;
            glm::vec3 c = grout ? glm::vec3(0.22f, 0.21f, 0.20f) : glm::vec3(0.47f, 0.45f, 0.42f) * (0.85f + 0.3f * tone);
            c *= 0.7f + 0.5f * grain.at(u, v);
            c *= 0.7f + 0.4f * dirt.at(u, v);
            c *= 1.0f - 0.6f * cracks.at(x, y);
            height.at(x, y) = grout ? 0.0f : saturate(edge * 20.0f) + 0.2f * grain.at(u, v) - cracks.at(x, y);
            return pack(c);
        }));
        ids.pavementNormal = add(normalMap("street_pavement_n", height, 2.5f));
    }
    {  // Rusted metal: flaking paint over rust, rust running down.
        const Fbm flake = fbmFor(8, 5), run = fbmFor(16, 3);
        ids.rust = add(paint("street_rust", small, [&](float u, float v, int, int) {
            const float f = flake.at(u, v) + 0.25f * (run.at(u, v * 0.1f) - 0.5f);
            const glm::vec3 paintColor(0.30f, 0.33f, 0.32f), rustColor(0.46f, 0.26f, 0.12f);
            glm::vec3 c = mix(paintColor, rustColor, saturate((f - 0.45f) * 6.0f));
            c *= 0.75f + 0.5f * flake.at(u * 4.0f, v * 4.0f);
            return pack(c);
        }));
    }
    {  // Painted metal (vehicles, the drone): olive drab, scratches, dirt towards the bottom.
        const Fbm dirt = fbmFor(4, 5);
        Field scratches(small);
        Rng rng = rngFor();
        drawCracks(scratches, rng, 30, 12, 0.6f);
        ids.paint = add(paint("street_paint", small, [&](float u, float v, int x, int y) {
            glm::vec3 c = glm::vec3(0.30f, 0.31f, 0.26f) * (0.8f + 0.3f * dirt.at(u, v));
            c = mix(c, glm::vec3(0.55f, 0.55f, 0.52f), scratches.at(x, y));
            return pack(c);
        }));
    }
    {  // Wood: five planks with grain, dark gaps.
        const Fbm grain = fbmFor(4, 4);
        const uint64_t plankSeed = hashInts(seed, 0x3D);
        ids.wood = add(paint("street_wood", small, [&](float u, float v, int, int) {
            const int plank = static_cast<int>(v * 5.0f);
            const float fv = fract(v * 5.0f);
            const float ring = 0.5f + 0.5f * detSin((v * 5.0f + grain.at(u * 0.25f, v) * 2.5f) * 2.0f * kPi * 6.0f);
            const float tone = hashUnit(plankSeed, static_cast<uint64_t>(plank));
            glm::vec3 c = mix(glm::vec3(0.45f, 0.34f, 0.21f), glm::vec3(0.31f, 0.23f, 0.14f), ring * 0.6f + tone * 0.4f);
            if (fv < 0.04f || fv > 0.96f) c *= 0.35f;
            return pack(c);
        }));
    }
    {  // Sandbag cloth: a plain weave, khaki with dirt.
        const Fbm dirt = fbmFor(4, 5);
        Field height(small);
        ids.cloth = add(paint("street_cloth", small, [&](float u, float v, int x, int y) {
            const float warp = 0.5f + 0.5f * detSin(u * 2.0f * kPi * 48.0f);
            const float weft = 0.5f + 0.5f * detSin(v * 2.0f * kPi * 48.0f);
            const bool over = (static_cast<int>(u * 48.0f) + static_cast<int>(v * 48.0f)) & 1;
            const float h = over ? warp : weft;
            height.at(x, y) = h;
            glm::vec3 c = glm::vec3(0.50f, 0.45f, 0.33f) * (0.8f + 0.25f * h);
            c *= 0.6f + 0.5f * dirt.at(u, v);
            return pack(c);
        }));
        ids.clothNormal = add(normalMap("street_cloth_n", height, 1.5f));
    }
    {  // Dark window glass: sky reflection towards the top, grime, a crack star.
        const Fbm grime = fbmFor(4, 4);
        Field cracks(small);
        Rng rng = rngFor();
        drawCracks(cracks, rng, 5, static_cast<int>(small / 4), 0.6f);
        ids.glass = add(paint("street_glass", small, [&](float u, float v, int x, int y) {
            glm::vec3 c = mix(glm::vec3(0.16f, 0.17f, 0.19f), glm::vec3(0.05f, 0.05f, 0.06f), v);
            c = mix(c, glm::vec3(0.30f, 0.28f, 0.24f), saturate((grime.at(u, v) - 0.55f) * 3.0f));
            c = mix(c, glm::vec3(0.6f), cracks.at(x, y) * 0.7f);
            return pack(c);
        }));
    }
    {  // A lit window from outside: warm curtains in folds.
        const Fbm stain = fbmFor(4, 3);
        ids.windowLit = add(paint("street_window_lit", small, [&](float u, float v, int, int) {
            const float fold = 0.5f + 0.5f * detSin(u * 2.0f * kPi * 7.0f);
            glm::vec3 c = mix(glm::vec3(0.78f, 0.55f, 0.30f), glm::vec3(0.95f, 0.78f, 0.50f), fold);
            c *= 0.75f + 0.35f * stain.at(u, v);
            return pack(c);
        }));
    }
    {  // Chain-link fence: two families of diagonal wires, a few torn holes; alpha is coverage.
        const Fbm rust = fbmFor(8, 3), holes = fbmFor(4, 3);
        ids.fence = add(paint("street_fence", small, [&](float u, float v, int, int) {
            const float a = fract((u + v) * 12.0f), b = fract((u - v) * 12.0f);
            const float d = std::min(std::min(a, 1.0f - a), std::min(b, 1.0f - b));
            const bool wire = d < 0.06f && holes.at(u, v) < 0.68f;
            const glm::vec3 c = mix(glm::vec3(0.55f, 0.56f, 0.55f), glm::vec3(0.42f, 0.27f, 0.15f), rust.at(u, v));
            return pack(c, wire ? 1.0f : 0.0f);
        }));
    }
    {  // A torn propaganda banner: dark red field, black border and chevron, ragged bottom, holes.
        const Fbm rag = fbmFor(8, 4), dirt = fbmFor(4, 4);
        Rng rng = rngFor();
        std::vector<glm::vec3> bulletHoles;  // (u, v, radius)
        for (int i = 0; i < 12; ++i) bulletHoles.emplace_back(rng.unit(), rng.range(0.1f, 0.8f), rng.range(0.008f, 0.02f));
        ids.banner = add(paint("street_banner", small, [&](float u, float v, int, int) {
            bool cloth = v < 0.78f + 0.2f * rag.at(u, 0.5f) && u > 0.02f && u < 0.98f;
            for (const glm::vec3& h : bulletHoles)
                if ((u - h.x) * (u - h.x) + (v - h.y) * (v - h.y) < h.z * h.z) cloth = false;
            glm::vec3 c(0.42f, 0.05f, 0.04f);
            const float border = std::min(std::min(u, 1.0f - u), v);
            if (border < 0.07f) c = glm::vec3(0.06f);
            const float cx = std::abs(u - 0.5f), cy = v - 0.25f;  // a chevron pointing down
            if (cy > cx * 1.2f && cy < cx * 1.2f + 0.12f && cx < 0.3f) c = glm::vec3(0.08f);
            c *= 0.7f + 0.5f * dirt.at(u, v);
            return pack(c, cloth ? 1.0f : 0.0f);
        }));
    }
    return ids;
}

}  // namespace cf::render::street
