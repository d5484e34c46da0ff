// CHECK / DCHECK: programmer-error assertions (pbrt-v4 style).
//
// CHECK is always on; DCHECK only in builds without NDEBUG. A failed check prints
// "file:line: CHECK failed: expr" (plus the operands for the comparison forms) and aborts.
// Never use these for user input or command-stream contents: those get a cf::Error or a GPU
// fault state instead.
#pragma once

#include <sstream>
#include <string>

namespace cf::detail {

[[noreturn]] void checkFailed(const char* file, int line, const char* expr, const std::string& detail);

template <typename A, typename B>
std::string formatOperands(const A& a, const B& b) {
    std::ostringstream s;
    s << "(" << a << " vs. " << b << ")";
    return s.str();
}

}  // namespace cf::detail

#define CHECK(cond)                                                        \
    do {                                                                   \
        if (!(cond)) [[unlikely]]                                          \
            ::cf::detail::checkFailed(__FILE__, __LINE__, #cond, {});      \
    } while (false)

#define CHECK_MSG(cond, msg)                                               \
    do {                                                                   \
        if (!(cond)) [[unlikely]] {                                        \
            std::ostringstream cf_check_s_;                                \
            cf_check_s_ << msg;                                            \
            ::cf::detail::checkFailed(__FILE__, __LINE__, #cond, cf_check_s_.str()); \
        }                                                                  \
    } while (false)

#define CF_CHECK_OP(a, b, op)                                              \
    do {                                                                   \
        const auto& cf_a_ = (a);                                           \
        const auto& cf_b_ = (b);                                           \
        if (!(cf_a_ op cf_b_)) [[unlikely]]                                \
            ::cf::detail::checkFailed(__FILE__, __LINE__, #a " " #op " " #b, \
                                      ::cf::detail::formatOperands(cf_a_, cf_b_)); \
    } while (false)

#define CHECK_EQ(a, b) CF_CHECK_OP(a, b, ==)
#define CHECK_NE(a, b) CF_CHECK_OP(a, b, !=)
#define CHECK_LT(a, b) CF_CHECK_OP(a, b, <)
#define CHECK_LE(a, b) CF_CHECK_OP(a, b, <=)
#define CHECK_GT(a, b) CF_CHECK_OP(a, b, >)
#define CHECK_GE(a, b) CF_CHECK_OP(a, b, >=)

#ifdef NDEBUG
#define DCHECK(cond) do { (void)sizeof(cond); } while (false)
#define DCHECK_EQ(a, b) do { (void)sizeof(a); (void)sizeof(b); } while (false)
#define DCHECK_LT(a, b) do { (void)sizeof(a); (void)sizeof(b); } while (false)
#define DCHECK_LE(a, b) do { (void)sizeof(a); (void)sizeof(b); } while (false)
#else
#define DCHECK(cond) CHECK(cond)
#define DCHECK_EQ(a, b) CHECK_EQ(a, b)
#define DCHECK_LT(a, b) CHECK_LT(a, b)
#define DCHECK_LE(a, b) CHECK_LE(a, b)
#endif
