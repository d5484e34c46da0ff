// The sky pass: the pixels no geometry covered.
#include "passes/commands.h"

#include "programs.h"

namespace cf::render {

namespace a = cmdbuf::args;
using cmdbuf::Method;

Status writeSky(alloc::SubListWriter& w, const PassContext& ctx) {
    const Scene& scene = ctx.scene;
    const FrameResources& res = ctx.res;
    // A full-screen triangle at the far plane, depth LEQUAL without writes: only pixels no
    // geometry covered pass.
    const uint32_t desc[6] = {kFpSky, 1, f2u(scene.skyColor.x), f2u(scene.skyColor.y), f2u(scene.skyColor.z), 0};
    const uint32_t consumer = 4 * gcm::kPutWords + kFullScreenTriangleWords;
    return w.embed(desc, consumer, [&](cmdbuf::CommandWriter& c, uint32_t io) {
        return c.put(a::NV4097_SET_DEPTH_FUNC{.func = gcm::CompareFunc::LEQUAL}) && c.put(a::NV4097_SET_DEPTH_MASK{.enable = false}) &&
               c.put(a::NV4097_SET_CULL_FACE_ENABLE{.enable = false}) &&
               c.put(a::NV4097_SET_SHADER_PROGRAM{.location = gcm::LocationPlus1::MAIN, .offset = io}) &&
               fullScreenTriangle(c, res.fullScreenVb);
    });
}

}  // namespace cf::render
