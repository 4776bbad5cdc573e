#pragma once
// Counter-based random numbers: a value is a pure function of (pixel, sample index, stream),
// never of the order in which threads ran, so every pass is bit-identical for any thread count.
#include <cstdint>

namespace obscura {
// PCG output permutation as a hash (Jarzynski & Olano 2020, "Hash Functions for GPU Rendering").
inline uint32_t pcg_hash(uint32_t v) {
    uint32_t state = v * 747796405u + 2891336453u;
    uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}
inline uint32_t hash_combine(uint32_t a, uint32_t b) { return pcg_hash(a ^ (pcg_hash(b) + 0x9e3779b9u)); }
// Uniform in [0, 1): the top 24 bits, so the result is exactly representable and never 1.
inline float to_unit_float(uint32_t bits) { return float(bits >> 8) * (1.0f / 16777216.0f); }
// The random number for (pixel x, y; sample; stream): stream separates independent uses.
inline float random01(uint32_t x, uint32_t y, uint32_t sample, uint32_t stream) {
    return to_unit_float(hash_combine(hash_combine(hash_combine(x, y), sample), stream));
}
}  // namespace obscura
