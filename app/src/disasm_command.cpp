#include "app/disasm_command.h"

#include "app/file_io.h"
#include "cmdbuf/disasm.h"

namespace cf::app {

cf::Status runDisasm(const DisasmOptions& options, std::ostream& out) {
    if (!options.raw) {
        return Error{"capture files are not supported yet", options.path,
                     "pass --raw to list a file of little-endian 32-bit RSX words", ExitCode::kUsage};
    }
    auto file = readRawWords(options.path);
    if (!file) return file.error();
    cmdbuf::disassemble(file->words, out, 0);
    if (file->trailingBytes) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%08zx  !! %zu trailing byte(s): not a whole 32-bit word\n",
                      file->words.size() * 4, file->trailingBytes);
        out << buf;
    }
    return {};
}

}  // namespace cf::app
