// User-facing errors: what went wrong, where, and why.
//
// Bad user input (an unreadable file, a malformed field, an impossible option) is reported with
// a cf::Error value, never with CHECK. The command line turns it into a message on stderr and
// the exit code of DESIGN.md's contract (ExitCode).
#pragma once

#include <string>
#include <utility>
#include <variant>

#include "common/check.h"

namespace cf {

// Exit codes of the `cellframe` command-line contract.
enum class ExitCode : int {
    kOk = 0,
    kUsage = 2,       // bad command line
    kBadInput = 3,    // unreadable or invalid input file
    kGpuFault = 4,    // the emulated RSX faulted
    kCheckFailed = 5, // stress violations, reference mismatch, capture mismatch
};

struct Error {
    std::string what;   // what failed, e.g. "cannot read command stream"
    std::string where;  // file, field or position, e.g. "stream.bin" or "scene.gltf: nodes[3].camera"
    std::string why;    // the reason, e.g. "file is empty"
    ExitCode code = ExitCode::kBadInput;

    // "where: what: why" (parts that are empty are left out).
    std::string message() const;
};

// A value or an Error. Small on purpose: C++20 has no std::expected.
template <typename T>
class [[nodiscard]] Result {
public:
    Result(T value) : m_v(std::move(value)) {}  // NOLINT: implicit by design
    Result(Error error) : m_v(std::move(error)) {}  // NOLINT

    bool ok() const { return m_v.index() == 0; }
    explicit operator bool() const { return ok(); }

    T& value() & { CHECK(ok()); return std::get<0>(m_v); }
    const T& value() const& { CHECK(ok()); return std::get<0>(m_v); }
    T&& value() && { CHECK(ok()); return std::get<0>(std::move(m_v)); }
    const Error& error() const { CHECK(!ok()); return std::get<1>(m_v); }

    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }

private:
    std::variant<T, Error> m_v;
};

// Result<void>: success or an Error.
class [[nodiscard]] Status {
public:
    Status() = default;
    Status(Error error) : m_error(std::move(error)), m_ok(false) {}  // NOLINT
    bool ok() const { return m_ok; }
    explicit operator bool() const { return m_ok; }
    const Error& error() const { CHECK(!m_ok); return m_error; }

private:
    Error m_error;
    bool m_ok = true;
};

}  // namespace cf
