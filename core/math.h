#pragma once
// Vector types for the whole renderer. GLM, with names short enough for formulas.
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <cmath>
#include <cstdint>

namespace obscura {
using glm::vec2; using glm::vec3; using glm::vec4;
using glm::dvec3; using glm::dvec4; using glm::dmat4; using glm::mat3; using glm::mat4;
using glm::ivec2;

inline bool all_finite(vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
inline bool all_finite(dvec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
inline float clamp01(float x) { return x < 0.f ? 0.f : (x > 1.f ? 1.f : x); }

// Unit vector, or `fallback` when v has zero length or is not finite. Every normalisation
// of data that came from a file goes through here, so no NaN can be born of a bad normal.
inline vec3 safe_normalize(vec3 v, vec3 fallback) {
    float len2 = glm::dot(v, v);
    if (!(len2 > 1e-30f) || !std::isfinite(len2)) return fallback;
    return v / std::sqrt(len2);
}

// An orthonormal basis around unit n (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
inline void orthonormal_basis(vec3 n, vec3& t, vec3& b) {
    float sign = std::copysign(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x);
    b = vec3(c, sign + n.y * n.y * a, -n.y);
}
}  // namespace obscura
