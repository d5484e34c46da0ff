// Writes an example raw RSX stream (little-endian words, IO offset 0 = first word): a main
// list whose slot CALLs a light's sub-list written into two fence-guarded blocks, in the shape
// of Killzone 2's light pass (seeds/killzone2-deferred-rendering-notes.txt):
//   main list  0x000  CALL block A, then a back-end label write freeing block B, SET_REFERENCE,
//                     and a JUMP to the end of the stream (where put is)
//   block A    0x100  occlusion query on a null-shader pass, then JUMP to block B
//   block B    0x200  first command: back-end label write freeing block A; then the light drawn
//                     under conditional rendering with depth bounds and the stencil mark; RETURN
#include <cstdio>
#include <vector>

#include "cmdbuf/writer.h"

using namespace cmdbuf;
namespace g = cmdbuf::gcm;

namespace {

constexpr uint32_t kBlockA = 0x100, kBlockB = 0x200, kBlockWords = 0x40, kEnd = 0x300;
constexpr uint32_t kFenceA = 64, kFenceB = 65;  // user labels, one per block
constexpr uint32_t kQueryReport = 0x40;         // report entry of the light's occlusion query

bool fence(CommandWriter& w, uint32_t label, uint32_t value) {
    return w.put(args::NV4097_SET_SEMAPHORE_OFFSET{.offset = label * 16}) &&
           w.put(args::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = value});
}

bool lightVolume(CommandWriter& w) {
    const uint32_t draw = args::NV4097_DRAW_ARRAYS{.first = 0, .count = 36}.pack();
    return w.put(args::NV4097_SET_BEGIN_END{.primitive = g::Primitive::TRIANGLES}) &&
           w.putNonIncreasing(Method::NV4097_DRAW_ARRAYS, 0, {&draw, 1}) &&
           w.put(args::NV4097_SET_BEGIN_END{.primitive = g::Primitive::END});
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s OUT.rsx\n", argv[0]);
        return 2;
    }
    std::vector<uint32_t> mem(kEnd / 4, 0);

    CommandWriter main(std::span<uint32_t>(mem).subspan(0, kBlockA / 4), 0);
    bool ok = main.call(kBlockA) && fence(main, kFenceB, 0) && main.put(args::NV406E_SET_REFERENCE{.value = 1}) &&
              main.jump(kEnd);  // past the blocks, to put (the end of the file)

    // Block A: the occlusion query, colour and depth writes off (a null-shader pass).
    CommandWriter a(std::span<uint32_t>(mem).subspan(kBlockA / 4, kBlockWords), kBlockA);
    ok = ok &&
         // The light volume's vertices: float3 positions at local offset 0.
         a.put(args::NV4097_SET_VERTEX_DATA_ARRAY_FORMAT{.type = g::VertexType::F, .size = 3, .stride = 12}, 0) &&
         a.put(args::NV4097_SET_VERTEX_DATA_ARRAY_OFFSET{.offset = 0, .location = g::Location::LOCAL}, 0) &&
         a.put(args::NV4097_SET_COLOR_MASK{}) && a.put(args::NV4097_SET_DEPTH_MASK{.enable = false}) &&
         a.put(args::NV4097_SET_CULL_FACE{.face = g::CullFace::BACK}) &&
         a.put(args::NV4097_CLEAR_REPORT_VALUE{.type = g::ReportType::ZPASS_PIXEL_CNT}) &&
         a.put(args::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = true}) && lightVolume(a) &&
         a.put(args::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = false}) &&
         a.put(args::NV4097_GET_REPORT{.offset = kQueryReport, .type = g::ReportType::ZPASS_PIXEL_CNT}) &&
         a.jump(kBlockB);

    // Block B: frees A first, then the light under the query's verdict.
    CommandWriter b(std::span<uint32_t>(mem).subspan(kBlockB / 4, kBlockWords), kBlockB);
    ok = ok && fence(b, kFenceA, 0) &&
         b.put(args::NV4097_SET_RENDER_ENABLE{.mode = g::RenderEnableMode::conditional, .report = kQueryReport}) &&
         b.put(args::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = true}) &&
         b.put(args::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.25f}) &&
         b.put(args::NV4097_SET_DEPTH_BOUNDS_MAX{.value = 0.75f}) &&
         // Back faces with GEQUAL mark the stencil …
         b.put(args::NV4097_SET_STENCIL_TEST_ENABLE{.enable = true}) &&
         b.put(args::NV4097_SET_STENCIL_FUNC{.func = g::CompareFunc::ALWAYS}) &&
         b.put(args::NV4097_SET_STENCIL_OP_ZPASS{.op = g::StencilOp::REPLACE}) &&
         b.put(args::NV4097_SET_DEPTH_FUNC{.func = g::CompareFunc::GEQUAL}) &&
         b.put(args::NV4097_SET_CULL_FACE{.face = g::CullFace::FRONT}) && lightVolume(b) &&
         // … front faces with LEQUAL shade where it is marked, adding into the accumulation buffer.
         b.put(args::NV4097_SET_STENCIL_FUNC{.func = g::CompareFunc::EQUAL}) &&
         b.put(args::NV4097_SET_DEPTH_FUNC{.func = g::CompareFunc::LEQUAL}) &&
         b.put(args::NV4097_SET_CULL_FACE{.face = g::CullFace::BACK}) &&
         b.put(args::NV4097_SET_COLOR_MASK{.b = true, .g = true, .r = true, .a = true}) &&
         b.put(args::NV4097_SET_BLEND_ENABLE{.enable = true}) &&
         b.put(args::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = g::BlendFactor::ONE, .alpha = g::BlendFactor::ONE}) &&
         b.put(args::NV4097_SET_BLEND_FUNC_DFACTOR{.rgb = g::BlendFactor::ONE, .alpha = g::BlendFactor::ONE}) &&
         b.put(args::NV4097_SET_SHADER_PROGRAM{.location = g::LocationPlus1::LOCAL, .offset = 0x10000}) &&
         lightVolume(b) &&
         b.put(args::NV4097_SET_RENDER_ENABLE{.mode = g::RenderEnableMode::always, .report = 0}) &&
         b.put(args::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = false}) && b.ret();
    if (!ok) {
        std::fprintf(stderr, "example stream does not fit its blocks\n");
        return 1;
    }

    std::FILE* f = std::fopen(argv[1], "wb");
    if (!f) {
        std::perror(argv[1]);
        return 1;
    }
    for (uint32_t w : mem) {
        const unsigned char le[4] = {static_cast<unsigned char>(w), static_cast<unsigned char>(w >> 8),
                                     static_cast<unsigned char>(w >> 16), static_cast<unsigned char>(w >> 24)};
        std::fwrite(le, 1, 4, f);
    }
    return std::fclose(f) == 0 ? 0 : 1;
}
