#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "cmdbuf/disasm.h"
#include "cmdbuf/writer.h"

using namespace cmdbuf;
namespace g = cmdbuf::gcm;

namespace {

// A small hand-built stream: the sync and light-pass commands Killzone 2's frame leans on,
// a multi-word packet, flow words, and three kinds of bad word at the end.
std::vector<uint32_t> smallStream() {
    std::vector<uint32_t> buf(64);
    CommandWriter w(buf);
    bool ok = true;
    ok &= w.put(args::NV4097_SET_SEMAPHORE_OFFSET{.offset = 0x460});
    ok &= w.put(args::NV4097_BACK_END_WRITE_SEMAPHORE_RELEASE{.value = 1});
    ok &= w.put(args::NV4097_SET_ZPASS_PIXEL_COUNT_ENABLE{.enable = true});
    ok &= w.put(args::NV4097_GET_REPORT{.offset = 0x40, .type = g::ReportType::ZPASS_PIXEL_CNT});
    ok &= w.put(args::NV4097_SET_RENDER_ENABLE{.mode = g::RenderEnableMode::conditional, .report = 0x40});
    ok &= w.put(args::NV4097_SET_DEPTH_BOUNDS_TEST_ENABLE{.enable = true});
    ok &= w.put(args::NV4097_SET_DEPTH_BOUNDS_MIN{.value = 0.25f});
    ok &= w.put(args::NV4097_SET_DEPTH_BOUNDS_MAX{.value = 0.75f});
    ok &= w.put(args::NV4097_SET_STENCIL_FUNC{.func = g::CompareFunc::ALWAYS});
    ok &= w.put(args::NV4097_SET_BLEND_FUNC_SFACTOR{.rgb = g::BlendFactor::ONE, .alpha = g::BlendFactor::ONE});
    const uint32_t offs[2] = {std::bit_cast<uint32_t>(640.f), std::bit_cast<uint32_t>(360.f)};
    ok &= w.putArray(Method::NV4097_SET_VIEWPORT_OFFSET, 0, offs);
    ok &= w.put(args::NV4097_SET_BEGIN_END{.primitive = g::Primitive::TRIANGLES});
    const uint32_t draws[2] = {args::NV4097_DRAW_ARRAYS{.first = 0, .count = 256}.pack(),
                               args::NV4097_DRAW_ARRAYS{.first = 256, .count = 36}.pack()};
    ok &= w.putNonIncreasing(Method::NV4097_DRAW_ARRAYS, 0, draws);
    ok &= w.put(args::NV4097_SET_BEGIN_END{.primitive = g::Primitive::END});
    ok &= w.put(args::NV4097_SET_TEXTURE_ADDRESS{.wrap_s = g::TextureWrap::CLAMP_TO_EDGE,
                                                 .zfunc = g::TextureZfunc::LEQUAL}, 2);
    ok &= w.nop();
    ok &= w.call(0x200);
    ok &= w.ret();
    ok &= w.jump(0x100);
    ok &= w.jumpToSelf() != ~0u;
    ok &= w.putWord(0x00010000);           // invalid header
    ok &= w.putWord(methodHeader(0x0390, 1));  // unknown method
    ok &= w.putWord(0x12345678);
    ok &= w.putWord(methodHeader(0x1F00, 4));  // truncated: wants 4 data words
    ok &= w.putWord(0x3F800000);
    EXPECT_TRUE(ok);
    buf.resize(w.size());
    return buf;
}

std::string goldenPath() { return std::string(CELLFRAME_SOURCE_DIR) + "/tests/golden/disasm_small.txt"; }

}  // namespace

TEST(Disasm, ListsTheExampleFormat) {
    const std::string text = disassemble(smallStream());
    EXPECT_NE(text.find("NV4097_SET_DEPTH_BOUNDS_MIN 0.25\n"), std::string::npos) << text;
    EXPECT_NE(text.find("NV4097_SET_RENDER_ENABLE conditional report=0x40\n"), std::string::npos) << text;
    EXPECT_NE(text.find("00041e98 02000040"), std::string::npos) << text;  // raw words on the line
    EXPECT_NE(text.find("(to self: spin)"), std::string::npos) << text;
}

TEST(Disasm, FlagsBadWordsAndKeepsGoing) {
    std::ostringstream out;
    const DisasmStats s = disassemble(smallStream(), out);
    const std::string text = out.str();
    EXPECT_EQ(s.flagged, 4u) << text;  // invalid, unknown method, truncated header, its orphan word
    EXPECT_NE(text.find("!! invalid command word"), std::string::npos);
    EXPECT_NE(text.find("!! unknown method 0x0390"), std::string::npos);
    EXPECT_NE(text.find("!! truncated packet: header wants 4 data words, 1 remain"), std::string::npos);
}

// The golden listing. To update it after an intended change of the format:
//   CELLFRAME_UPDATE_GOLDEN=1 build/tests/cmdbuf_codec_test --gtest_filter='Disasm.Golden*'
// then review `git diff tests/golden/` before committing.
TEST(Disasm, GoldenSmallStream) {
    const std::string text = disassemble(smallStream());
    if (std::getenv("CELLFRAME_UPDATE_GOLDEN")) {
        std::ofstream(goldenPath()) << text;
        GTEST_SKIP() << "golden file rewritten: " << goldenPath();
    }
    std::ifstream in(goldenPath());
    ASSERT_TRUE(in) << "missing " << goldenPath();
    std::stringstream golden;
    golden << in.rdbuf();
    EXPECT_EQ(text, golden.str()) << "listing differs from " << goldenPath()
                                  << " (see the comment above this test to update it)";
}
