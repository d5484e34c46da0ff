// splitmix64 (Steele, Lea & Flood): the stress workloads' and timing noise's generator — tiny,
// every output bit well mixed, and a pure function of its seed, so a run is reproducible.
#pragma once

#include <cstdint>

namespace cf::display::testing {

constexpr uint64_t mix(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

struct Rng {
    uint64_t s;
    uint64_t next() { return s = mix(s); }
    uint32_t below(uint32_t n) { return n ? static_cast<uint32_t>(next() % n) : 0; }
};

}  // namespace cf::display::testing
