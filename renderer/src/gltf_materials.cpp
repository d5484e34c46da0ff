// Stage 3 of the glTF loader, materials and textures (gltf_scene.h): glTF's metallic-roughness
// material → the Killzone 2 G-buffer terms (the mapping functions are gltf_loader.cpp's, shared
// with the exporter), and each texture a material uses decoded once per colour space. Trusts
// stage 2 (gltf_schema.cpp) for the material, texture and image indices and for factor ranges;
// trusts nothing in an image's bytes: stb decodes them only after the size and the scene's texel
// budget are checked.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include <stb/stb_image.h>

#include "gltf_scene.h"

namespace cf::render::gltf {
namespace {

uint32_t packArgb(const uint8_t* rgba) {
    return uint32_t{rgba[3]} << 24 | uint32_t{rgba[0]} << 16 | uint32_t{rgba[1]} << 8 | uint32_t{rgba[2]};
}

float srgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

}  // namespace

cf::Result<int> SceneBuilder::materialFor(int gltfMaterial) {
    if (auto it = m_materials.find(gltfMaterial); it != m_materials.end()) return it->second;
    Material m;
    if (gltfMaterial < 0) {
        // The spec's default material: white, metallic 1, roughness 1.
        m.name = "default";
        m.specPower = specPowerFromRoughness(1.0f);
        m.specIntensity = specIntensityFromMetallic(1.0f);
    } else {
        cf::Status s = convertMaterial(static_cast<size_t>(gltfMaterial), m);
        if (!s) return s.error();
    }
    m_scene.materials.push_back(std::move(m));
    const int index = static_cast<int>(m_scene.materials.size() - 1);
    m_materials[gltfMaterial] = index;
    return index;
}

cf::Status SceneBuilder::convertMaterial(size_t mi, Material& m) {
    const tinygltf::Material& g = m_model.materials[mi];
    const std::string path = at("materials", mi);
    const tinygltf::PbrMetallicRoughness& pbr = g.pbrMetallicRoughness;
    m.name = g.name.empty() ? path : g.name;
    if (pbr.baseColorFactor.size() == 4) {
        m.albedo = glm::vec3(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2]);
        m.alpha = static_cast<float>(pbr.baseColorFactor[3]);
    }
    m.specPower = specPowerFromRoughness(static_cast<float>(pbr.roughnessFactor));
    m.specIntensity = specIntensityFromMetallic(static_cast<float>(pbr.metallicFactor));
    if (pbr.metallicRoughnessTexture.index >= 0)
        note(path + ": metallicRoughnessTexture is ignored (the factors alone set specPower and specIntensity)");
    if (g.occlusionTexture.index >= 0) note(path + ": occlusionTexture is ignored (the bake computes occlusion)");
    if (g.extensions.count("KHR_materials_pbrSpecularGlossiness"))
        note(path + ": KHR_materials_pbrSpecularGlossiness is not supported (pbrMetallicRoughness is used)");

    if (pbr.baseColorTexture.index >= 0) {
        cf::Result<int> t = textureFor(pbr.baseColorTexture, true, dot(path, "pbrMetallicRoughness.baseColorTexture"));
        if (!t) return t.error();
        m.albedoTexture = *t;
    }
    if (g.normalTexture.index >= 0) {
        tinygltf::TextureInfo asInfo;
        asInfo.index = g.normalTexture.index;
        asInfo.texCoord = g.normalTexture.texCoord;
        asInfo.extensions = g.normalTexture.extensions;
        cf::Result<int> t = textureFor(asInfo, false, dot(path, "normalTexture"));
        if (!t) return t.error();
        m.normalTexture = *t;
        m.normalScale = static_cast<float>(g.normalTexture.scale);
    }

    // Emissive: Material has no emissive texture, so a texture scales the factor by its mean
    // (linear) colour — the same total emitted light, without the pattern.
    glm::vec3 emissive(0.0f);
    if (g.emissiveFactor.size() == 3) emissive = glm::vec3(g.emissiveFactor[0], g.emissiveFactor[1], g.emissiveFactor[2]);
    if (auto it = g.extensions.find("KHR_materials_emissive_strength"); it != g.extensions.end())
        if (it->second.Has("emissiveStrength") && it->second.Get("emissiveStrength").IsNumber())
            emissive *= static_cast<float>(it->second.Get("emissiveStrength").GetNumberAsDouble());
    if (g.emissiveTexture.index >= 0 && emissive != glm::vec3(0.0f)) {
        cf::Result<int> t = textureFor(g.emissiveTexture, true, dot(path, "emissiveTexture"));
        if (!t) return t.error();
        emissive *= meanLinearColor(m_scene.textures[static_cast<size_t>(*t)]);
        note(path + ": emissiveTexture is approximated by its mean colour");
    }
    m.emissive = emissive;

    if (g.alphaMode == "MASK") {
        m.alphaMask = true;
        m.alphaCutoff = static_cast<float>(g.alphaCutoff);
    } else if (g.alphaMode == "BLEND") {
        // The deferred G-buffer cannot blend: blended surfaces go to the forward pass.
        m.blend = true;
    } else {
        m.alpha = 1.0f;  // OPAQUE ignores alpha (spec 3.9.4)
    }
    m.doubleSided = g.doubleSided;
    return {};
}

glm::vec3 SceneBuilder::meanLinearColor(const Texture& t) {
    glm::dvec3 sum(0.0);
    for (uint32_t texel : t.texels) {
        const glm::vec3 c(((texel >> 16) & 0xFF) / 255.0f, ((texel >> 8) & 0xFF) / 255.0f, (texel & 0xFF) / 255.0f);
        sum += glm::dvec3(t.srgb ? glm::vec3(srgbToLinear(c.r), srgbToLinear(c.g), srgbToLinear(c.b)) : c);
    }
    return t.texels.empty() ? glm::vec3(1.0f) : glm::vec3(sum / static_cast<double>(t.texels.size()));
}

// The scene texture for a glTF texture used as colour (srgb) or data; decoded once per use.
cf::Result<int> SceneBuilder::textureFor(const tinygltf::TextureInfo& info, bool srgb, const std::string& field) {
    const auto ti = static_cast<size_t>(info.index);
    if (info.texCoord != 0) note(field + ": uses TEXCOORD_" + std::to_string(info.texCoord) + "; only TEXCOORD_0 is read");
    if (info.extensions.count("KHR_texture_transform")) note(field + ": KHR_texture_transform is ignored");
    const tinygltf::Texture& tex = m_model.textures[ti];
    if (tex.source < 0)
        return error(at("textures", ti) + ".source", "the texture has no image (extension image formats are not supported)",
                     "unsupported glTF");
    const auto ii = static_cast<size_t>(tex.source);
    const auto key = std::make_pair(ii, srgb);
    if (auto it = m_textures.find(key); it != m_textures.end()) return it->second;
    const tinygltf::Image& image = m_model.images[ii];
    const std::string imagePath = at("images", ii);
    auto bad = [&](const std::string& why) { return error(imagePath, why + " (used by " + field + ")", "cannot load glTF texture"); };
    if (image.image.empty()) return bad("the image has no data");
    if (image.image.size() > static_cast<size_t>(std::numeric_limits<int>::max())) return bad("the image is too large");
    const int size = static_cast<int>(image.image.size());
    int w = 0, h = 0, comp = 0;
    if (!stbi_info_from_memory(image.image.data(), size, &w, &h, &comp))
        return bad(std::string("cannot decode the image: ") + (stbi_failure_reason() ? stbi_failure_reason() : "unknown format"));
    if (w <= 0 || h <= 0 || uint64_t(w) * uint64_t(h) > kMaxImagePixels)
        return bad("image size " + std::to_string(w) + "x" + std::to_string(h) + " is not supported");
    m_texels += uint64_t(w) * uint64_t(h);
    if (m_texels > kMaxSceneTexels)
        return bad("the scene's textures exceed " + std::to_string(kMaxSceneTexels) + " texels (the loader's limit)");
    // stb expands grey, grey+alpha and RGB to RGBA (alpha 255), and 16-bit to 8-bit.
    uint8_t* rgba = stbi_load_from_memory(image.image.data(), size, &w, &h, &comp, 4);
    if (!rgba) return bad(std::string("cannot decode the image: ") + (stbi_failure_reason() ? stbi_failure_reason() : "unknown format"));
    Texture t;
    t.name = !image.name.empty() ? image.name : !image.uri.empty() && image.uri.rfind("data:", 0) != 0 ? image.uri : imagePath;
    t.width = static_cast<uint32_t>(w);
    t.height = static_cast<uint32_t>(h);
    t.srgb = srgb;
    t.texels.resize(size_t{t.width} * t.height);
    for (size_t i = 0; i < t.texels.size(); ++i) t.texels[i] = packArgb(rgba + i * 4);
    stbi_image_free(rgba);
    m_scene.textures.push_back(std::move(t));
    const int index = static_cast<int>(m_scene.textures.size() - 1);
    m_textures[key] = index;
    return index;
}

}  // namespace cf::render::gltf
