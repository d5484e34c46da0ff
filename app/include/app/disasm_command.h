// `cellframe disasm FILE --raw`: list a file of raw little-endian RSX words.
#pragma once

#include <ostream>
#include <string>

#include "common/error.h"

namespace cf::app {

struct DisasmOptions {
    std::string path;
    bool raw = false;
};

// Writes the listing to `out`. Returns kOk, or an Error (exit code inside) for bad input.
cf::Status runDisasm(const DisasmOptions& options, std::ostream& out);

}  // namespace cf::app
