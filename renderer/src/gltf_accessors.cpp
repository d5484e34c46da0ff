// Stage 3 of the glTF loader, accessors (gltf_scene.h): a checked view of an accessor's
// elements inside its buffer. Trusts stage 2 (gltf_schema.cpp) for the accessor's and buffer
// view's indices, types and counts (count >= 1, byteStride a multiple of 4 in [4, 252]) and
// loadGltf for tinygltf's buffers matching the JSON; proves here that the accessor has the
// format its use allows, that its offsets are aligned and that every element lies inside its
// buffer view and the view inside its buffer. A view that passes can be read without bounds
// checks (AccessorView); the values themselves (NaN, index range) are checked by their readers.
#include <algorithm>
#include <string>

#include "gltf_scene.h"

namespace cf::render::gltf {
namespace {

const char* componentTypeName(int componentType) {
    switch (componentType) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
        case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
        default: return "?";
    }
}

std::string typeName(int components) {
    return components == 1 ? "SCALAR" : "VEC" + std::to_string(components);
}

}  // namespace

cf::Result<AccessorView> SceneBuilder::accessorView(int accessorIndex, const std::string& usedBy, const Format& format) {
    const auto ai = static_cast<size_t>(accessorIndex);
    const tinygltf::Accessor& acc = m_model.accessors[ai];
    const std::string path = at("accessors", ai);
    const std::string use = " (used by " + usedBy + ")";
    if (acc.sparse.isSparse) return error(dot(path, "sparse"), "sparse accessors are not supported" + use, "unsupported glTF");
    const int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
    if (comps != format.components)
        return error(dot(path, "type"), "expected " + typeName(format.components) + ", got a " + std::to_string(comps) +
                                            "-component type" + use);
    if (std::find(format.componentTypes.begin(), format.componentTypes.end(), acc.componentType) == format.componentTypes.end())
        return error(dot(path, "componentType"), std::string(componentTypeName(acc.componentType)) + " is not allowed here" + use);
    const bool isInteger = acc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT;
    if (isInteger && acc.normalized != format.integersNormalized)
        return error(dot(path, "normalized"), std::string("must be ") + (format.integersNormalized ? "true" : "false") +
                                                  " for " + componentTypeName(acc.componentType) + use);
    AccessorView v;
    v.count = acc.count;
    v.componentType = acc.componentType;
    v.components = comps;
    v.normalized = acc.normalized;
    if (acc.bufferView < 0) {  // all zeros, as the spec says
        if (acc.count > kMaxAccessorWithoutData)
            return error(dot(path, "count"), "count " + std::to_string(acc.count) + " without a bufferView (at most " +
                                                 std::to_string(kMaxAccessorWithoutData) + ")" + use, "unsupported glTF");
        return v;
    }

    const auto vi = static_cast<size_t>(acc.bufferView);
    const tinygltf::BufferView& view = m_model.bufferViews[vi];
    const tinygltf::Buffer& buffer = m_model.buffers[static_cast<size_t>(view.buffer)];
    const size_t compSize = static_cast<size_t>(componentSize(acc.componentType));
    const size_t elementSize = compSize * static_cast<size_t>(comps);
    const size_t stride = view.byteStride ? view.byteStride : elementSize;
    if (stride < elementSize)
        return error(at("bufferViews", vi) + ".byteStride",
                     "byteStride " + std::to_string(stride) + " < element size " + std::to_string(elementSize) + use);
    if (acc.byteOffset % compSize != 0 || view.byteOffset % compSize != 0)
        return error(dot(path, "byteOffset"), "not aligned to the " + std::to_string(compSize) + "-byte component size" + use);
    // Overflow-safe: counts and offsets are < 2^31, stride <= 252.
    const uint64_t end = uint64_t{acc.byteOffset} + uint64_t{acc.count - 1} * stride + elementSize;
    if (end > view.byteLength)
        return error(path, "byteOffset " + std::to_string(acc.byteOffset) + " + " + std::to_string(acc.count) +
                               " elements × stride " + std::to_string(stride) + " needs " + std::to_string(end) +
                               " bytes > bufferViews[" + std::to_string(vi) + "].byteLength " +
                               std::to_string(view.byteLength) + use);
    if (uint64_t{view.byteOffset} + view.byteLength > buffer.data.size())
        return error(at("bufferViews", vi), "byteOffset " + std::to_string(view.byteOffset) + " + byteLength " +
                                                std::to_string(view.byteLength) + " > buffer size " +
                                                std::to_string(buffer.data.size()) + use);
    v.bytes = buffer.data.data() + view.byteOffset + acc.byteOffset;
    v.stride = stride;
    return v;
}

}  // namespace cf::render::gltf
