// Accessor contents: decoded values (sparse included) checked against min/max, finiteness and the
// rules of how each accessor is used (indices, unit normals, animation times...).
#include "scene/gltf/validator.h"

namespace obscura::gltf_validation {

// Decodes all components of an accessor (base data plus sparse substitution) into doubles.
// Returns false when the data is not available; sparse index problems are reported.
bool Validator::decode_accessor(size_t index, std::vector<double>& values) {
    const AccessorInfo& a = accessors_[index];
    if (!a.fits) return false;
    const int64_t comps = a.components;
    const int size = component_size(a.component_type);
    const std::string p = ptr("/accessors", index);
    if (a.buffer_view >= 0) {
        const BufferViewInfo& v = views_[size_t(a.buffer_view)];
        const BufferInfo& b = buffers_[size_t(v.buffer)];
        if (!b.has_data || __int128(v.byte_offset) + v.byte_length > __int128(b.data.size())) return false;
        const uint8_t* base = b.data.data() + v.byte_offset + a.byte_offset;
        const int64_t stride = v.byte_stride > 0 ? v.byte_stride : a.element_length;
        values.resize(size_t(a.count * comps));
        int64_t offsets[16];
        for (int c = 0; c < comps; ++c) offsets[c] = component_offset(a.type, a.component_type, c);
        // One loop per component type keeps the per-value switch out of the hot loop.
        auto decode = [&](auto read) {
            double* out = values.data();
            for (int64_t e = 0; e < a.count; ++e, base += stride)
                for (int c = 0; c < comps; ++c) *out++ = read(base + offsets[c]);
        };
        switch (a.component_type) {
            case kByte: decode([](const uint8_t* q) { return double(int8_t(q[0])); }); break;
            case kUnsignedByte: decode([](const uint8_t* q) { return double(q[0]); }); break;
            case kShort: decode([](const uint8_t* q) { int16_t x; std::memcpy(&x, q, 2); return double(x); }); break;
            case kUnsignedShort: decode([](const uint8_t* q) { uint16_t x; std::memcpy(&x, q, 2); return double(x); }); break;
            case kUnsignedInt: decode([](const uint8_t* q) { uint32_t x; std::memcpy(&x, q, 4); return double(x); }); break;
            default: decode([](const uint8_t* q) { float x; std::memcpy(&x, q, 4); return double(x); }); break;
        }
    } else {
        if (!a.sparse.present || a.count * comps > kMaxSyntheticComponents) return false;
        values.assign(size_t(a.count * comps), 0.0);
    }
    if (!a.sparse.present) return true;
    const SparseInfo& s = a.sparse;
    const BufferViewInfo& iv = views_[size_t(s.indices_view)];
    const BufferViewInfo& vv = views_[size_t(s.values_view)];
    const BufferInfo& ib = buffers_[size_t(iv.buffer)];
    const BufferInfo& vb = buffers_[size_t(vv.buffer)];
    if (!ib.has_data || !vb.has_data || __int128(iv.byte_offset) + iv.byte_length > __int128(ib.data.size()) ||
        __int128(vv.byte_offset) + vv.byte_length > __int128(vb.data.size()))
        return false;
    const int isize = component_size(s.indices_component_type);
    const uint8_t* indices = ib.data.data() + iv.byte_offset + s.indices_offset;
    const uint8_t* sparse_values = vb.data.data() + vv.byte_offset + s.values_offset;
    int64_t last = -1;
    int reported = 0;
    for (int64_t k = 0; k < s.count; ++k) {
        const int64_t target = int64_t(read_component(indices + k * isize, s.indices_component_type));
        if (last >= 0 && target <= last && reported++ < kMaxReportsPerCheck)
            error("ACCESSOR_SPARSE_INDICES_NON_INCREASING", ptr(p, "sparse"), "Accessor sparse indices element at index " + std::to_string(k) +
                  " is less than or equal to previous: " + std::to_string(target) + " <= " + std::to_string(last) + ".");
        last = target;
        if (target >= a.count) {
            if (reported++ < kMaxReportsPerCheck)
                error("ACCESSOR_SPARSE_INDEX_OOB", ptr(p, "sparse"), "Accessor sparse indices element at index " + std::to_string(k) +
                      " is greater than or equal to the number of accessor elements: " + std::to_string(target) + " >= " + std::to_string(a.count) + ".");
            continue;
        }
        for (int c = 0; c < comps; ++c)
            values[size_t(target * comps + c)] = read_component(sparse_values + k * a.element_length + component_offset(a.type, a.component_type, c), a.component_type);
    }
    (void)size;
    return true;
}

double Validator::read_component(const uint8_t* p, int64_t ct) {
    switch (ct) {
        case kByte: return double(int8_t(p[0]));
        case kUnsignedByte: return double(p[0]);
        case kShort: { int16_t v; std::memcpy(&v, p, 2); return double(v); }
        case kUnsignedShort: { uint16_t v; std::memcpy(&v, p, 2); return double(v); }
        case kUnsignedInt: { uint32_t v; std::memcpy(&v, p, 4); return double(v); }
        case kFloat: { float v; std::memcpy(&v, p, 4); return double(v); }
        default: return 0.0;
    }
}

double Validator::normalize(double v, int64_t ct) {
    switch (ct) {
        case kByte: return std::max(v / 127.0, -1.0);
        case kUnsignedByte: return v / 255.0;
        case kShort: return std::max(v / 32767.0, -1.0);
        case kUnsignedShort: return v / 65535.0;
        default: return v;
    }
}

void Validator::check_accessor_data() {
    std::vector<std::vector<size_t>> checks_by_accessor(accessors_.size());
    for (size_t i = 0; i < checks_.size(); ++i) checks_by_accessor[checks_[i].accessor].push_back(i);
    std::vector<double> values;
    for (size_t i = 0; i < accessors_.size(); ++i) {
        if (issues_.size() >= kMaxIssues) return;
        values.clear();
        if (!decode_accessor(i, values)) continue;
        check_values(i, values);
        for (size_t c : checks_by_accessor[i]) run_check(checks_[c], values);
    }
}

// Usage-independent content rules: finite floats, declared min/max equal the actual ones.
void Validator::check_values(size_t index, const std::vector<double>& values) {
    const AccessorInfo& a = accessors_[index];
    const std::string p = ptr("/accessors", index);
    const size_t comps = size_t(a.components);
    int invalid = 0;
    std::vector<double> lo(comps, std::numeric_limits<double>::infinity()), hi(comps, -std::numeric_limits<double>::infinity());
    for (size_t e = 0; e + comps <= values.size(); e += comps) {
        for (size_t c = 0; c < comps; ++c) {
            const double v = values[e + c];
            if (!std::isfinite(v)) {
                if (invalid++ < kMaxReportsPerCheck) error("ACCESSOR_INVALID_FLOAT", p, "Accessor element at index " + std::to_string(e + c) + " is " + number_text(v) + ".");
                continue;
            }
            lo[c] = std::min(lo[c], v);
            hi[c] = std::max(hi[c], v);
        }
    }
    // Declared float bounds are compared at float precision (they are meant to be float values).
    auto declared = [&](double d) { return a.is_float() ? double(float(d)) : d; };
    auto count_outside = [&](size_t c, double bound, bool below) {
        size_t n = 0;
        for (size_t k = c; k < values.size(); k += comps)
            if (std::isfinite(values[k]) && (below ? values[k] < bound : values[k] > bound)) ++n;
        return n;
    };
    if (a.min.size() == comps) {
        for (size_t c = 0; c < comps; ++c) {
            const double d = declared(a.min[c]);
            if (std::isfinite(lo[c]) && d != lo[c]) {
                const std::string mp = ptr(ptr(p, "min"), c);
                error("ACCESSOR_MIN_MISMATCH", mp, "Declared minimum value for this component (" + number_text(a.min[c]) + ") does not match actual minimum (" + number_text(lo[c]) + ").");
                if (const size_t n = count_outside(c, d, true))
                    error("ACCESSOR_ELEMENT_OUT_OF_MIN_BOUND", mp, "Accessor contains " + std::to_string(n) + " element(s) less than declared minimum value " + number_text(a.min[c]) + ".");
            }
        }
    }
    if (a.max.size() == comps) {
        for (size_t c = 0; c < comps; ++c) {
            const double d = declared(a.max[c]);
            if (std::isfinite(hi[c]) && d != hi[c]) {
                const std::string mp = ptr(ptr(p, "max"), c);
                error("ACCESSOR_MAX_MISMATCH", mp, "Declared maximum value for this component (" + number_text(a.max[c]) + ") does not match actual maximum (" + number_text(hi[c]) + ").");
                if (const size_t n = count_outside(c, d, false))
                    error("ACCESSOR_ELEMENT_OUT_OF_MAX_BOUND", mp, "Accessor contains " + std::to_string(n) + " element(s) greater than declared maximum value " + number_text(a.max[c]) + ".");
            }
        }
    }
}

void Validator::run_check(const RegisteredCheck& check, const std::vector<double>& values) {
    const AccessorInfo& a = accessors_[check.accessor];
    const size_t comps = size_t(a.components);
    const size_t count = values.size() / std::max<size_t>(comps, 1);
    const std::string& p = check.pointer;
    auto value = [&](size_t e, size_t c) { return a.is_float() ? values[e * comps + c] : normalize(values[e * comps + c], a.component_type); };
    int reports = 0;
    auto report = [&](const char* code, const std::string& message) {
        if (reports++ < kMaxReportsPerCheck) error(code, p, message);
    };
    switch (check.kind) {
        case DataCheck::Indices: {
            const double restart = a.component_type == kUnsignedByte ? 255.0 : a.component_type == kUnsignedShort ? 65535.0 : 4294967295.0;
            for (size_t e = 0; e < count; ++e) {
                const double v = values[e];
                if (check.max_vertex_index >= -1 && check.max_vertex_index >= 0 && v > double(check.max_vertex_index))
                    report("ACCESSOR_INDEX_OOB", "Indices accessor element at index " + std::to_string(e) + " has value " + number_text(v) +
                           " that is greater than the maximum vertex index available (" + std::to_string(check.max_vertex_index) + ").");
                if (v == restart)
                    report("ACCESSOR_INDEX_PRIMITIVE_RESTART", "Indices accessor contains primitive restart value (" + number_text(v) + ") at index " + std::to_string(e) + ".");
            }
            break;
        }
        case DataCheck::UnitNormal:
        case DataCheck::UnitTangent: {
            if (comps < 3) break;
            for (size_t e = 0; e < count; ++e) {
                const double x = value(e, 0), y = value(e, 1), z = value(e, 2);
                const double length = std::sqrt(x * x + y * y + z * z);
                // Deviation from Khronos: exporters write zero vectors for degenerate faces;
                // they carry no direction to get wrong, and the loader regenerates them.
                const bool zero = length < kZeroVectorLength;
                if (std::isfinite(length) && !zero && std::abs(length - 1.0) > kUnitLengthThresholdVec3)
                    report("ACCESSOR_VECTOR3_NON_UNIT", "Vector3 at accessor indices " + std::to_string(e * comps) + ".." + std::to_string(e * comps + 2) +
                           " is not of unit length: " + number_text(length) + ".");
                if (check.kind == DataCheck::UnitTangent && comps == 4) {
                    const double w = value(e, 3);
                    if (w != 1.0 && w != -1.0)
                        report("ACCESSOR_INVALID_SIGN", "Vector3 with sign at accessor indices " + std::to_string(e * comps) + ".." + std::to_string(e * comps + 3) +
                               " has invalid w component: " + number_text(w) + ". Must be 1.0 or -1.0.");
                }
            }
            break;
        }
        case DataCheck::ClampedColor:
            for (size_t k = 0; k < values.size(); ++k)
                if (values[k] < 0.0 || values[k] > 1.0)
                    report("ACCESSOR_NON_CLAMPED", "Accessor element at index " + std::to_string(k) + " is not clamped to 0..1 range: " + number_text(values[k]) + ".");
            break;
        case DataCheck::AnimationInput: {
            double last = -1.0;
            bool have_last = false;
            for (size_t k = 0; k < values.size(); ++k) {
                const double v = values[k];
                if (!std::isfinite(v)) continue;
                if (v < 0.0) {
                    report("ACCESSOR_ANIMATION_INPUT_NEGATIVE", "Animation input accessor element at index " + std::to_string(k) + " is negative: " + number_text(v) + ".");
                    continue;
                }
                if (have_last && v <= last)
                    report("ACCESSOR_ANIMATION_INPUT_NON_INCREASING", "Animation input accessor element at index " + std::to_string(k) +
                           " is less than or equal to previous: " + number_text(v) + " <= " + number_text(last) + ".");
                last = v;
                have_last = true;
            }
            break;
        }
        case DataCheck::RotationOutput: {
            if (comps != 4) break;
            for (size_t e = 0; e < count; ++e) {
                if (check.cubic && e % 3 != 1) continue;  // tangents need not be unit
                double sum = 0.0;
                for (size_t c = 0; c < 4; ++c) sum += value(e, c) * value(e, c);
                const double length = std::sqrt(sum);
                if (std::isfinite(length) && std::abs(length - 1.0) > kUnitLengthThresholdVec4)
                    report("ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION", "Animation sampler output accessor element at indices " +
                           std::to_string(e * 4) + ".." + std::to_string(e * 4 + 3) + " is not of unit length: " + number_text(length) + ".");
            }
            break;
        }
        case DataCheck::InverseBindMatrix: {
            if (comps != 16) break;
            for (size_t e = 0; e < count; ++e)
                for (size_t c : {3, 7, 11, 15}) {
                    const double v = values[e * 16 + c];
                    if (v != (c == 15 ? 1.0 : 0.0))
                        report("ACCESSOR_INVALID_IBM", "Matrix element at index " + std::to_string(e * 16 + c) + " (component index " + std::to_string(c) +
                               ") contains invalid value: " + number_text(v) + ".");
                }
            break;
        }
        case DataCheck::Weights: {
            if (comps != 4) break;
            for (size_t e = 0; e < count; ++e) {
                double sum = 0.0;
                for (size_t c = 0; c < 4; ++c) {
                    const double w = value(e, c);
                    if (w < 0.0)
                        report("ACCESSOR_WEIGHTS_NEGATIVE", "Weights accessor element at index " + std::to_string(e * 4 + c) + " (component index " +
                               std::to_string(c) + ") has negative value " + number_text(w) + ".");
                    sum += w;
                }
                // One WEIGHTS set of 4 values tolerates the error of one 8-bit quantization step.
                if (std::isfinite(sum) && std::abs(sum - 1.0) > kUnitSumThresholdStep && weights_sets_single(check))
                    report("ACCESSOR_WEIGHTS_NON_NORMALIZED", "Weights accessor elements (at indices " + std::to_string(e * 4) + ".." + std::to_string(e * 4 + 3) +
                           ") have non-normalized sum: " + number_text(sum) + ".");
            }
            break;
        }
    }
}

// The sum rule applies to all WEIGHTS_n sets together; it is only checked for primitives with
// exactly one set, registered for WEIGHTS_0 (pointer ".../attributes/WEIGHTS_0").
bool Validator::weights_sets_single(const RegisteredCheck& check) const {
    const std::string attributes_ptr = check.pointer.substr(0, check.pointer.rfind('/'));
    const json* attributes = nullptr;
    try {
        attributes = &root_.at(json::json_pointer(attributes_ptr));
    } catch (const std::exception&) {
        return false;
    }
    return attributes->is_object() && !attributes->contains("WEIGHTS_1");
}

}  // namespace obscura::gltf_validation
