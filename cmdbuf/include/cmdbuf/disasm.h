// The disassembler: one line per command, in the listing format of `cellframe disasm`.
//
//   byte offset  raw word(s)        text
//   00000010     00040384 3e800000  NV4097_SET_DEPTH_BOUNDS_MIN 0.25
//   00000018     00041e98 02000040  NV4097_SET_RENDER_ENABLE conditional report=0x40
//   00000020     20000100           JUMP 0x100
//
// A packet of one data word is one line. A longer packet is a header line followed by one line
// per data word. Bad words never stop the listing: an invalid header, an unknown method and a
// truncated final packet are each flagged with "!!" and the walk goes on with the next word.
// A run of identical NOP words (padding) is one line. The listing is linear (it does not
// follow jumps).
#pragma once

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <span>
#include <string>

namespace cmdbuf {

struct DisasmStats {
    size_t commands = 0;  // lines describing a command (NOP, method word, flow word)
    size_t flagged = 0;   // lines marked "!!"
};

// `baseOffset` is the byte offset printed for words[0].
DisasmStats disassemble(std::span<const uint32_t> words, std::ostream& out, uint32_t baseOffset = 0);
std::string disassemble(std::span<const uint32_t> words, uint32_t baseOffset = 0);

}  // namespace cmdbuf
