#include "common/error.h"

namespace cf {

std::string Error::message() const {
    std::string s;
    auto append = [&s](const std::string& part) {
        if (part.empty()) return;
        if (!s.empty()) s += ": ";
        s += part;
    };
    append(where);
    append(what);
    append(why);
    return s;
}

}  // namespace cf
