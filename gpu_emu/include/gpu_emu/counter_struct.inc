// The body of one counter struct, derived from counters.inc. Include it inside the struct after
// defining
//
//   CF_COUNTER_STRUCT                                   the struct's name
//   CF_COUNTER_SELECT(Draw, Observed, Rsx, Pass)        CF_COUNTER_IF_<the struct's column>
//
// It declares the selected counters (zero-initialised, in list order), zipCounters(o, f) — f(mine,
// theirs) for each of them — and +=, -=, +, - over the counters only (other fields keep the left
// operand's values), and == over every field. Both macros are undefined at the end.
#ifndef CF_COUNTER_STRUCT
#error "define CF_COUNTER_STRUCT before including gpu_emu/counter_struct.inc"
#endif
#ifndef CF_COUNTER_SELECT
#error "define CF_COUNTER_SELECT(Draw, Observed, Rsx, Pass) before including gpu_emu/counter_struct.inc"
#endif

#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) \
    CF_COUNTER_SELECT(Draw, Observed, Rsx, Pass)(Type name{};)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER

template <class F>
void zipCounters(const CF_COUNTER_STRUCT& o, F&& f) {
#define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) \
    CF_COUNTER_SELECT(Draw, Observed, Rsx, Pass)(f(name, o.name);)
#include "gpu_emu/counters.inc"
#undef CF_COUNTER
}
CF_COUNTER_STRUCT& operator+=(const CF_COUNTER_STRUCT& o) {
    zipCounters(o, [](auto& a, const auto& b) { ::cf::gpu::counterAdd(a, b); });
    return *this;
}
CF_COUNTER_STRUCT& operator-=(const CF_COUNTER_STRUCT& o) {
    zipCounters(o, [](auto& a, const auto& b) { ::cf::gpu::counterSub(a, b); });
    return *this;
}
friend CF_COUNTER_STRUCT operator+(CF_COUNTER_STRUCT a, const CF_COUNTER_STRUCT& b) { return a += b; }
friend CF_COUNTER_STRUCT operator-(CF_COUNTER_STRUCT a, const CF_COUNTER_STRUCT& b) { return a -= b; }
bool operator==(const CF_COUNTER_STRUCT&) const = default;

#undef CF_COUNTER_SELECT
#undef CF_COUNTER_STRUCT
