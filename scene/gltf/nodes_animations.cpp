// Nodes and their hierarchy, skins, cameras, animations and scenes.
#include "scene/gltf/validator.h"

namespace obscura::gltf_validation {

void Validator::check_nodes() {
    nodes_.resize(root_count("nodes"));
    for_each_root_object("nodes", [&](const json& o, const std::string& p, size_t i) {
        NodeInfo& n = nodes_[i];
        check_common(o, p, Loc::Node);
        n.camera = get_index(o, p, "camera", false);
        resolve(n.camera, root_count("cameras"), ptr(p, "camera"));
        n.children = get_indices(o, p, "children", false);
        for (size_t k = 0; k < n.children.size(); ++k)
            if (n.children[k] >= 0 && !resolve(n.children[k], nodes_.size(), ptr(ptr(p, "children"), k))) n.children[k] = -1;
        n.skin = get_index(o, p, "skin", false);
        resolve(n.skin, root_count("skins"), ptr(p, "skin"));
        n.mesh = get_index(o, p, "mesh", false);
        const bool mesh_ok = resolve(n.mesh, meshes_.size(), ptr(p, "mesh"));
        if (!mesh_ok) n.mesh = -1;

        bool has_matrix = false, has_t = false, has_r = false, has_s = false, rotation_ok = false;
        const std::vector<double> matrix = get_numbers(o, p, "matrix", false, {16}, kAnyNumber, &has_matrix);
        get_numbers(o, p, "translation", false, {3}, kAnyNumber, &has_t);
        const std::vector<double> rotation = get_numbers(o, p, "rotation", false, {4}, Range{-1.0, 1.0}, &has_r, &rotation_ok);
        get_numbers(o, p, "scale", false, {3}, kAnyNumber, &has_s);
        n.has_matrix = has_matrix;
        if (has_matrix && (has_t || has_r || has_s))
            error("NODE_MATRIX_TRS", ptr(p, "matrix"), "A node can have either a matrix or any combination of translation/rotation/scale (TRS) properties.");
        if (matrix.size() == 16 && (matrix[3] != 0.0 || matrix[7] != 0.0 || matrix[11] != 0.0 || matrix[15] != 1.0))
            error("NODE_MATRIX_NON_TRS", ptr(p, "matrix"), "Matrix must be decomposable to TRS.");
        if (rotation_ok && rotation.size() == 4) {
            const double length = std::sqrt(rotation[0] * rotation[0] + rotation[1] * rotation[1] + rotation[2] * rotation[2] + rotation[3] * rotation[3]);
            if (std::abs(length - 1.0) > kUnitLengthThresholdVec4) error("ROTATION_NON_UNIT", ptr(p, "rotation"), "Rotation quaternion must be normalized.");
        }
        bool has_weights = false;
        const std::vector<double> weights = get_numbers(o, p, "weights", false, {}, kAnyNumber, &has_weights);
        if (has_weights) n.weights_count = int64_t(weights.size());
        if (member(o, "skin") && !member(o, "mesh")) error("UNSATISFIED_DEPENDENCY", ptr(p, "skin"), "Dependency failed. 'mesh' must be defined.");
        if (member(o, "weights") && !member(o, "mesh")) error("UNSATISFIED_DEPENDENCY", ptr(p, "weights"), "Dependency failed. 'mesh' must be defined.");
        if (mesh_ok) {
            const MeshInfo& mesh = meshes_[size_t(n.mesh)];
            if (has_weights && n.weights_count != mesh.target_count)
                error("NODE_WEIGHTS_INVALID", ptr(p, "weights"), "The length of weights array (" + std::to_string(n.weights_count) +
                      ") does not match the number of morph targets (" + std::to_string(mesh.target_count) + ").");
            if (n.skin >= 0 && !mesh.skinned)
                error("NODE_SKIN_WITH_NON_SKINNED_MESH", p, "Node has skin defined, but mesh has no joints data.");
        }
        if (const json* light = extension(o, "KHR_lights_punctual")) {
            const std::string lp = extension_ptr(p, "KHR_lights_punctual");
            check_common(*light, lp, Loc::Other);
            const int64_t index = get_index(*light, lp, "light", true);
            if (!have_lights_ext_) error("UNSATISFIED_DEPENDENCY", lp, "Dependency failed. '/extensions/KHR_lights_punctual' must be defined.");
            else resolve(index, light_count_, ptr(lp, "light"));
        }
        if (const json* visibility = extension(o, "KHR_node_visibility")) {
            const std::string vp = extension_ptr(p, "KHR_node_visibility");
            check_common(*visibility, vp, Loc::Other);
            get_bool(*visibility, vp, "visible");
        }
    });
    // Parents: each node may be the child of one node only.
    for (size_t i = 0; i < nodes_.size(); ++i) {
        for (size_t k = 0; k < nodes_[i].children.size(); ++k) {
            const int64_t c = nodes_[i].children[k];
            if (c < 0) continue;
            NodeInfo& child = nodes_[size_t(c)];
            if (child.parent >= 0) {
                error("NODE_PARENT_OVERRIDE", ptr(ptr(ptr("/nodes", i), "children"), k), "Value overrides parent of node " + std::to_string(c) + ".");
                continue;
            }
            child.parent = int64_t(i);
        }
    }
}

// Loops in the parent chain (every node has at most one parent, so walking up terminates
// unless it cycles). Nodes on a cycle are reported.
void Validator::check_node_hierarchy() {
    std::vector<uint8_t> state(nodes_.size(), 0);  // 0 unvisited, 1 on current walk, 2 done
    std::vector<size_t> walk;
    for (size_t start = 0; start < nodes_.size(); ++start) {
        walk.clear();
        int64_t n = int64_t(start);
        while (n >= 0 && state[size_t(n)] == 0) {
            state[size_t(n)] = 1;
            walk.push_back(size_t(n));
            n = nodes_[size_t(n)].parent;
        }
        if (n >= 0 && state[size_t(n)] == 1) {
            // n is on the cycle; report the cycle members in order.
            std::vector<size_t> cycle;
            int64_t m = n;
            do {
                cycle.push_back(size_t(m));
                m = nodes_[size_t(m)].parent;
            } while (m != n && m >= 0 && cycle.size() <= nodes_.size());
            std::sort(cycle.begin(), cycle.end());
            for (size_t c : cycle) {
                error("NODE_LOOP", ptr("/nodes", c), "Node is a part of a node loop.");
                in_loop_.insert(c);
            }
        }
        for (size_t w : walk) state[w] = 2;
    }
}

// The topmost ancestor of a node (itself if it is a root); -1 inside a loop.
int64_t Validator::root_of(int64_t node) const {
    int64_t n = node;
    for (size_t steps = 0; steps <= nodes_.size(); ++steps) {
        if (nodes_[size_t(n)].parent < 0) return n;
        n = nodes_[size_t(n)].parent;
    }
    return -1;
}

bool Validator::is_ancestor_or_self(int64_t ancestor, int64_t node) const {
    int64_t n = node;
    for (size_t steps = 0; n >= 0 && steps <= nodes_.size(); ++steps) {
        if (n == ancestor) return true;
        n = nodes_[size_t(n)].parent;
    }
    return false;
}

void Validator::check_skins() {
    for_each_root_object("skins", [&](const json& o, const std::string& p, size_t) {
        check_common(o, p, Loc::Skin);
        const int64_t ibm = get_index(o, p, "inverseBindMatrices", false);
        const int64_t skeleton = get_index(o, p, "skeleton", false);
        std::vector<int64_t> joints = get_indices(o, p, "joints", true);
        const std::string jp = ptr(p, "joints");
        for (size_t k = 0; k < joints.size(); ++k)
            if (joints[k] >= 0 && !resolve(joints[k], nodes_.size(), ptr(jp, k))) joints[k] = -1;
        const bool skeleton_ok = resolve(skeleton, nodes_.size(), ptr(p, "skeleton"));
        if (resolve(ibm, accessors_.size(), ptr(p, "inverseBindMatrices"))) {
            const AccessorInfo& a = accessors_[size_t(ibm)];
            const std::string ip = ptr(p, "inverseBindMatrices");
            bool ok = true;
            if (a.component_type >= 0 && a.components > 0 && !(a.type == "MAT4" && a.component_type == kFloat && !a.normalized)) {
                error("SKIN_IBM_INVALID_FORMAT", ip, "Invalid IBM accessor format '" + format_name(a.format()) + "'. Must be one of ('{MAT4, FLOAT}').");
                ok = false;
            }
            if (const BufferViewInfo* v = view_of(a); v && v->byte_stride > 0)
                error("SKIN_IBM_ACCESSOR_WITH_BYTESTRIDE", ip, "bufferView.byteStride must not be defined for buffer views used by inverse bind matrices accessors.");
            if (a.count > 0 && a.count < int64_t(joints.size()))
                error("INVALID_IBM_ACCESSOR_COUNT", ip, "IBM accessor must have at least " + std::to_string(joints.size()) + " elements. Found " + std::to_string(a.count) + ".");
            if (ok) register_check(size_t(ibm), DataCheck::InverseBindMatrix, ip);
        }
        // Joints must form one hierarchy; the skeleton, if given, must be an ancestor of all.
        int64_t common_root = -2;
        bool no_common = false;
        for (int64_t j : joints) {
            if (j < 0 || in_loop_.count(size_t(j))) continue;
            const int64_t r = root_of(j);
            if (r < 0) continue;
            if (common_root == -2) common_root = r;
            else if (common_root != r) no_common = true;
        }
        if (no_common) error("SKIN_NO_COMMON_ROOT", jp, "Joints do not have a common root.");
        else if (skeleton_ok)
            for (int64_t j : joints)
                if (j >= 0 && !is_ancestor_or_self(skeleton, j)) {
                    error("SKIN_SKELETON_INVALID", ptr(p, "skeleton"), "Skeleton node is not a common root.");
                    break;
                }
    });
}

void Validator::check_cameras() {
    for_each_root_object("cameras", [&](const json& o, const std::string& p, size_t) {
        check_common(o, p, Loc::Camera);
        get_string(o, p, "type", true);
        const json* perspective = get_object(o, p, "perspective", false);
        const json* orthographic = get_object(o, p, "orthographic", false);
        if ((member(o, "perspective") != nullptr) == (member(o, "orthographic") != nullptr))
            error("ONE_OF_MISMATCH", p, "Exactly one of ('orthographic', 'perspective') properties must be defined.");
        if (perspective) {
            const std::string pp = ptr(p, "perspective");
            check_common(*perspective, pp, Loc::Other);
            get_number(*perspective, pp, "aspectRatio", false, kPositive);
            get_number(*perspective, pp, "yfov", true, kPositive);
            const auto znear = get_number(*perspective, pp, "znear", true, kPositive);
            const auto zfar = get_number(*perspective, pp, "zfar", false, kPositive);
            if (znear && zfar && *zfar <= *znear) error("CAMERA_ZFAR_LEQUAL_ZNEAR", pp, "zfar must be greater than znear.");
        }
        if (orthographic) {
            const std::string op = ptr(p, "orthographic");
            check_common(*orthographic, op, Loc::Other);
            const auto xmag = get_number(*orthographic, op, "xmag", true, kAnyNumber);
            const auto ymag = get_number(*orthographic, op, "ymag", true, kAnyNumber);
            const auto znear = get_number(*orthographic, op, "znear", true, kNonNegative);
            const auto zfar = get_number(*orthographic, op, "zfar", true, kPositive);
            if (znear && zfar && *zfar <= *znear) error("CAMERA_ZFAR_LEQUAL_ZNEAR", op, "zfar must be greater than znear.");
            if ((xmag && *xmag == 0.0) || (ymag && *ymag == 0.0)) error("CAMERA_XMAG_YMAG_ZERO", op, "xmag and ymag must not be zero.");
        }
    });
}

bool Validator::is_normalized_int_format(const AccessorInfo& a) {
    return a.normalized && (a.component_type == kByte || a.component_type == kUnsignedByte || a.component_type == kShort || a.component_type == kUnsignedShort);
}

void Validator::check_animations() {
    for_each_root_object("animations", [&](const json& o, const std::string& p, size_t) {
        check_common(o, p, Loc::Animation);
        std::vector<SamplerInfo> samplers;
        if (const json* arr = get_array(o, p, "samplers", true)) {
            const std::string sp = ptr(p, "samplers");
            for (size_t i = 0; i < arr->size(); ++i) {
                SamplerInfo& s = samplers.emplace_back();
                const std::string ip = ptr(sp, i);
                if (!(*arr)[i].is_object()) { type_mismatch(ip, (*arr)[i], "object"); continue; }
                check_sampler((*arr)[i], ip, s);
            }
        }
        if (const json* arr = get_array(o, p, "channels", true)) {
            const std::string cp = ptr(p, "channels");
            std::map<std::pair<int64_t, std::string>, size_t> targets;
            for (size_t i = 0; i < arr->size(); ++i) {
                const std::string ip = ptr(cp, i);
                if (!(*arr)[i].is_object()) { type_mismatch(ip, (*arr)[i], "object"); continue; }
                check_channel((*arr)[i], ip, samplers, targets, i);
            }
        }
    });
}

void Validator::check_sampler(const json& o, const std::string& p, SamplerInfo& s) {
    check_common(o, p, Loc::AnimationSampler);
    s.input = get_index(o, p, "input", true);
    s.output = get_index(o, p, "output", true);
    if (const std::string* interpolation = get_string(o, p, "interpolation", false)) s.interpolation = *interpolation;
    const std::string ip = ptr(p, "input"), op = ptr(p, "output");
    if (!resolve(s.input, accessors_.size(), ip)) s.input = -1;
    if (!resolve(s.output, accessors_.size(), op)) s.output = -1;
    if (s.input >= 0) {
        const AccessorInfo& a = accessors_[size_t(s.input)];
        if (a.component_type >= 0 && a.components > 0 && !(a.type == "SCALAR" && a.component_type == kFloat && !a.normalized))
            error("ANIMATION_SAMPLER_INPUT_ACCESSOR_INVALID_FORMAT", ip, "Invalid Animation sampler input accessor format '" + format_name(a.format()) +
                  "'. Must be one of ('{SCALAR, FLOAT}').");
        else register_check(size_t(s.input), DataCheck::AnimationInput, ip);
        if (!a.has_min || !a.has_max)
            error("ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS", ip, "accessor.min and accessor.max must be defined for animation input accessor.");
        if (const BufferViewInfo* v = view_of(a); v && v->byte_stride > 0)
            error("ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE", ip, "bufferView.byteStride must not be defined for buffer views used by animation sampler accessors.");
        if (s.interpolation == "CUBICSPLINE" && a.count >= 0 && a.count < 2)
            error("ANIMATION_SAMPLER_INPUT_ACCESSOR_TOO_FEW_ELEMENTS", ip, "Animation sampler output accessor with 'CUBICSPLINE' interpolation must have at least 2 elements. Got " +
                  std::to_string(a.count) + ".");
    }
    if (s.output >= 0) {
        const AccessorInfo& a = accessors_[size_t(s.output)];
        if (const BufferViewInfo* v = view_of(a); v && v->byte_stride > 0)
            error("ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE", op, "bufferView.byteStride must not be defined for buffer views used by animation sampler accessors.");
    }
}

void Validator::check_channel(const json& o, const std::string& p, const std::vector<SamplerInfo>& samplers,
                              std::map<std::pair<int64_t, std::string>, size_t>& targets, size_t channel_index) {
    check_common(o, p, Loc::AnimationChannel);
    const int64_t sampler = get_index(o, p, "sampler", true);
    const bool sampler_ok = resolve(sampler, samplers.size(), ptr(p, "sampler"));
    const json* target = get_object(o, p, "target", true);
    if (!target) return;
    const std::string tp = ptr(p, "target");
    check_common(*target, tp, Loc::AnimationChannelTarget);
    const int64_t node = get_index(*target, tp, "node", false);
    const bool node_ok = resolve(node, nodes_.size(), ptr(tp, "node"));
    const std::string* path_value = get_string(*target, tp, "path", true);
    const std::string path = path_value ? *path_value : "";
    std::string pointer_key;
    if (const json* pointer_ext = extension(*target, "KHR_animation_pointer")) {
        const std::string xp = extension_ptr(tp, "KHR_animation_pointer");
        check_common(*pointer_ext, xp, Loc::Other);
        if (const std::string* pointer = get_string(*pointer_ext, xp, "pointer", true)) {
            if (!valid_json_pointer(*pointer))
                error("PATTERN_MISMATCH", ptr(xp, "pointer"), "Value '" + *pointer + "' does not match regexp pattern '^(?:\\/(?:[^/~]|~0|~1)*)*$'.");
            pointer_key = *pointer;
        }
        if (member(*target, "node"))
            error("KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_NODE", xp, "This extension requires the animation channel target node to be undefined.");
    }
    const bool trs = path == "translation" || path == "rotation" || path == "scale";
    if (node_ok) {
        const NodeInfo& n = nodes_[size_t(node)];
        if (trs && n.has_matrix)
            error("ANIMATION_CHANNEL_TARGET_NODE_MATRIX", tp, "Animation channel cannot target TRS properties of a node with defined matrix.");
        if (path == "weights" && (n.mesh < 0 || meshes_[size_t(n.mesh)].target_count == 0))
            error("ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS", tp, "Animation channel cannot target WEIGHTS when mesh does not have morph targets.");
    }
    // Two channels animating the same property of the same node conflict.
    if ((node_ok && (trs || path == "weights")) || !pointer_key.empty()) {
        const auto key = std::make_pair(node_ok ? node : -1, pointer_key.empty() ? path : "pointer:" + pointer_key);
        const auto [it, inserted] = targets.emplace(key, channel_index);
        if (!inserted) error("ANIMATION_DUPLICATE_TARGETS", tp, "Animation channel has the same target as channel " + std::to_string(it->second) + ".");
    }
    if (!sampler_ok) return;
    const SamplerInfo& s = samplers[size_t(sampler)];
    if (s.output < 0 || !(trs || path == "weights")) return;
    const AccessorInfo& out = accessors_[size_t(s.output)];
    const std::string sp = ptr(p, "sampler");
    if (out.component_type < 0 || out.components == 0) return;
    bool format_ok;
    std::string expected;
    if (path == "rotation") {
        format_ok = out.type == "VEC4" && ((out.component_type == kFloat && !out.normalized) || is_normalized_int_format(out));
        expected = "'{VEC4, FLOAT}', '{VEC4, BYTE normalized}', '{VEC4, UNSIGNED_BYTE normalized}', '{VEC4, SHORT normalized}', '{VEC4, UNSIGNED_SHORT normalized}'";
    } else if (path == "weights") {
        format_ok = out.type == "SCALAR" && ((out.component_type == kFloat && !out.normalized) || is_normalized_int_format(out));
        expected = "'{SCALAR, FLOAT}', '{SCALAR, BYTE normalized}', '{SCALAR, UNSIGNED_BYTE normalized}', '{SCALAR, SHORT normalized}', '{SCALAR, UNSIGNED_SHORT normalized}'";
    } else {
        format_ok = out.type == "VEC3" && out.component_type == kFloat && !out.normalized;
        expected = "'{VEC3, FLOAT}'";
    }
    if (!format_ok) {
        error("ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_FORMAT", sp, "Invalid animation sampler output accessor format '" + format_name(out.format()) +
              "' for path '" + path + "'. Must be one of (" + expected + ").");
        return;
    }
    const bool cubic = s.interpolation == "CUBICSPLINE";
    if (s.input >= 0) {
        const AccessorInfo& in = accessors_[size_t(s.input)];
        int64_t per_key = cubic ? 3 : 1;
        if (path == "weights") per_key *= node_ok && nodes_[size_t(node)].mesh >= 0 ? meshes_[size_t(nodes_[size_t(node)].mesh)].target_count : 0;
        if (in.count > 0 && out.count > 0 && per_key > 0 && __int128(in.count) * per_key != out.count)
            error("ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT", sp, "Animation sampler output accessor of count " +
                  std::to_string(int64_t(std::min<__int128>(__int128(in.count) * per_key, std::numeric_limits<int64_t>::max()))) +
                  " expected. Found " + std::to_string(out.count) + ".");
    }
    if (path == "rotation") register_check(size_t(s.output), DataCheck::RotationOutput, sp, cubic);
}

bool Validator::valid_json_pointer(const std::string& s) {
    if (s.empty()) return true;
    if (s[0] != '/') return false;
    for (size_t i = 0; i < s.size(); ++i)
        if (s[i] == '~' && (i + 1 >= s.size() || (s[i + 1] != '0' && s[i + 1] != '1'))) return false;
    return true;
}

void Validator::check_scenes() {
    const size_t scene_count = root_count("scenes");
    for_each_root_object("scenes", [&](const json& o, const std::string& p, size_t) {
        check_common(o, p, Loc::Scene);
        const std::vector<int64_t> roots = get_indices(o, p, "nodes", false);
        for (size_t k = 0; k < roots.size(); ++k) {
            const std::string np = ptr(ptr(p, "nodes"), k);
            if (roots[k] < 0 || !resolve(roots[k], nodes_.size(), np)) continue;
            if (nodes_[size_t(roots[k])].parent >= 0) error("SCENE_NON_ROOT_NODE", np, "Node " + std::to_string(roots[k]) + " is not a root node.");
        }
    });
    resolve(get_index(root_, "", "scene", false), scene_count, "/scene");
}

}  // namespace obscura::gltf_validation
