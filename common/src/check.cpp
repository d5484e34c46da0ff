#include "common/check.h"

#include <cstdio>
#include <cstdlib>

namespace cf::detail {

void checkFailed(const char* file, int line, const char* expr, const std::string& detail) {
    std::fprintf(stderr, "%s:%d: CHECK failed: %s%s%s\n", file, line, expr,
                 detail.empty() ? "" : " ", detail.c_str());
    std::fflush(stderr);
    std::abort();
}

}  // namespace cf::detail
