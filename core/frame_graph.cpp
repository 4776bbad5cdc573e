#include "core/frame_graph.h"

#include <algorithm>
#include <cstdio>
#include <queue>
#include <utility>

#include "core/check.h"
#include "core/error.h"
#include "core/timer.h"

namespace obscura {
namespace {
// Filament's TARGET reference count: large enough that decrements never reach zero.
constexpr uint32_t kPinned = 0x40000000u;

std::string quoted(const std::string& s) { return "'" + s + "'"; }

std::string dot_escape(const std::string& s) {
    std::string out;
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
    }
    return out;
}

void add_unique(std::vector<uint32_t>& list, uint32_t value) {
    if (std::find(list.begin(), list.end(), value) == list.end()) list.push_back(value);
}
}  // namespace

// ---- declaration --------------------------------------------------------------------------

bool FrameGraph::Pass::declares_read(uint32_t r) const { return std::find(reads.begin(), reads.end(), r) != reads.end(); }
bool FrameGraph::Pass::declares_write(uint32_t r) const { return std::find(writes.begin(), writes.end(), r) != writes.end(); }

ResourceId FrameGraph::add_resource(ResourceDesc desc, bool imported) {
    if (desc.name.empty()) throw Error("frame graph: a resource needs a name");
    for (const Resource& r : resources_)
        if (r.desc.name == desc.name) throw Error("frame graph: resource " + quoted(desc.name) + " is declared twice");
    Resource r;
    r.desc = std::move(desc);
    r.imported = imported;
    resources_.push_back(std::move(r));
    compiled_ = false;
    return ResourceId{uint32_t(resources_.size() - 1)};
}
ResourceId FrameGraph::create(ResourceDesc desc) { return add_resource(std::move(desc), false); }
ResourceId FrameGraph::import_resource(ResourceDesc desc) { return add_resource(std::move(desc), true); }

const FrameGraph::Resource& FrameGraph::resource(ResourceId id) const {
    if (!id.valid() || id.index >= resources_.size()) throw Error("frame graph: invalid resource id");
    return resources_[id.index];
}

void FrameGraph::set_payload(ResourceId id, void* object, const std::type_info* type) {
    resource(id);  // validates
    resources_[id.index].desc.payload = object;
    resources_[id.index].payload_type = type;
}

ResourceId FrameGraph::find(std::string_view name) const {
    for (size_t i = 0; i < resources_.size(); ++i)
        if (resources_[i].desc.name == name) return ResourceId{uint32_t(i)};
    throw Error("frame graph: no resource named " + quoted(std::string(name)));
}

ResourceId PassBuilder::read(ResourceId id) {
    graph_.resource(id);
    add_unique(graph_.passes_[pass_].reads, id.index);
    return id;
}
ResourceId PassBuilder::read(std::string_view name) { return read(graph_.find(name)); }
ResourceId PassBuilder::write(ResourceId id) {
    graph_.resource(id);
    add_unique(graph_.passes_[pass_].writes, id.index);
    return id;
}
ResourceId PassBuilder::write(std::string_view name) { return write(graph_.find(name)); }
void PassBuilder::side_effect(std::string why) {
    graph_.passes_[pass_].side_effect = true;
    graph_.passes_[pass_].side_effect_reason = std::move(why);
}

PassId FrameGraph::add_pass(std::string name, const Setup& setup, Execute execute) {
    if (name.empty()) throw Error("frame graph: a pass needs a name");
    for (const Pass& p : passes_)
        if (p.name == name) throw Error("frame graph: pass " + quoted(name) + " is declared twice");
    Pass pass;
    pass.name = std::move(name);
    pass.run = std::move(execute);
    passes_.push_back(std::move(pass));
    uint32_t index = uint32_t(passes_.size() - 1);
    compiled_ = false;
    try {
        PassBuilder builder(*this, index);
        if (setup) setup(builder);
    } catch (...) {
        passes_.pop_back();  // a setup that throws leaves no half-declared pass behind
        throw;
    }
    // Writers are registered only now, so that they are in declaration order and never dangle.
    for (uint32_t r : passes_[index].writes) resources_[r].writers.push_back(index);
    return PassId{index};
}

void FrameGraph::disable_pass(std::string_view name, std::string reason) {
    for (Pass& p : passes_)
        if (p.name == name) {
            p.disabled = true;
            p.disabled_reason = std::move(reason);
            compiled_ = false;
            return;
        }
    throw Error("frame graph: cannot disable unknown pass " + quoted(std::string(name)));
}

void FrameGraph::mark_target(ResourceId id) {
    resource(id);
    resources_[id.index].target = true;
    compiled_ = false;
}
void FrameGraph::mark_target(std::string_view name) { mark_target(find(name)); }

// ---- compile ------------------------------------------------------------------------------

void FrameGraph::compile() {
    compiled_ = false;
    order_.clear();
    const uint32_t pass_count = uint32_t(passes_.size());

    // Nodes: passes first, then one node per version of each resource. Version 0 is R before any
    // (enabled) writer ran, i.e. imported contents or nothing; version k is R after writer k.
    std::vector<std::vector<uint32_t>> active_writers(resources_.size());
    std::vector<uint32_t> first_version(resources_.size());
    uint32_t node_count = pass_count;
    for (size_t r = 0; r < resources_.size(); ++r) {
        for (uint32_t w : resources_[r].writers)
            if (!passes_[w].disabled) active_writers[r].push_back(w);
        first_version[r] = node_count;
        node_count += uint32_t(active_writers[r].size()) + 1;
    }
    std::vector<uint32_t> version_writer(node_count, UINT32_MAX);  // the pass that produced a version
    std::vector<uint32_t> version_resource(node_count, UINT32_MAX);
    for (size_t r = 0; r < resources_.size(); ++r)
        for (size_t k = 0; k <= active_writers[r].size(); ++k) {
            version_resource[first_version[r] + k] = uint32_t(r);
            if (k > 0) version_writer[first_version[r] + k] = active_writers[r][k - 1];
        }

    // Edges: the versions each enabled pass consumes (plain reads see the final version; a writer
    // consumes the version before its own write, which covers read-modify-write and the rule that
    // later writers depend on earlier ones) and the versions it produces.
    std::vector<std::vector<uint32_t>> inputs(pass_count), outputs(pass_count);
    for (uint32_t p = 0; p < pass_count; ++p) {
        const Pass& pass = passes_[p];
        if (pass.disabled) continue;
        for (uint32_t r : pass.writes) {
            const auto& ws = active_writers[r];
            uint32_t k = uint32_t(std::find(ws.begin(), ws.end(), p) - ws.begin());
            if (k > 0 || pass.declares_read(r)) add_unique(inputs[p], first_version[r] + k);
            outputs[p].push_back(first_version[r] + k + 1);
        }
        for (uint32_t r : pass.reads)
            if (!pass.declares_write(r)) add_unique(inputs[p], first_version[r] + uint32_t(active_writers[r].size()));
    }

    // Reference counts and the cull stack, as Filament's DependencyGraph::cull.
    std::vector<uint32_t> refs(node_count, 0);
    for (uint32_t p = 0; p < pass_count; ++p) {
        if (passes_[p].disabled) continue;
        refs[p] = uint32_t(outputs[p].size());
        if (passes_[p].side_effect || force_all_) refs[p] += kPinned;
        for (uint32_t v : inputs[p]) ++refs[v];
    }
    for (size_t r = 0; r < resources_.size(); ++r)
        if (resources_[r].target) refs[first_version[r] + active_writers[r].size()] += kPinned;
    std::vector<uint32_t> stack;
    for (uint32_t n = 0; n < node_count; ++n)
        if (refs[n] == 0 && (n >= pass_count || !passes_[n].disabled)) stack.push_back(n);
    while (!stack.empty()) {
        uint32_t n = stack.back();
        stack.pop_back();
        if (n < pass_count) {
            for (uint32_t v : inputs[n])
                if (--refs[v] == 0) stack.push_back(v);
        } else if (uint32_t w = version_writer[n]; w != UINT32_MAX) {
            if (--refs[w] == 0) stack.push_back(w);
        }
    }
    for (uint32_t p = 0; p < pass_count; ++p) passes_[p].live = !passes_[p].disabled && refs[p] > 0;

    // A disabled pass must not be needed: the renderer disables only passes whose outputs it skips.
    for (const Pass& d : passes_) {
        if (!d.disabled) continue;
        for (uint32_t r : d.writes) {
            std::string why = " (" + d.disabled_reason + ")";
            if (resources_[r].target)
                throw Error("frame graph: target " + quoted(resources_[r].desc.name) + " is written by disabled pass " +
                            quoted(d.name) + why);
            for (const Pass& p : passes_)
                if (p.live && p.declares_read(r))
                    throw Error("frame graph: pass " + quoted(p.name) + " reads " + quoted(resources_[r].desc.name) +
                                " which disabled pass " + quoted(d.name) + " writes" + why);
        }
    }
    // Every version a live pass consumes, or a target, must come from a writer or from outside.
    for (uint32_t p = 0; p < pass_count; ++p) {
        if (!passes_[p].live) continue;
        for (uint32_t v : inputs[p]) {
            const Resource& r = resources_[version_resource[v]];
            if (version_writer[v] == UINT32_MAX && !r.imported)
                throw Error("pass " + quoted(passes_[p].name) + " reads " + quoted(r.desc.name) + " but nothing writes it");
        }
    }
    for (size_t r = 0; r < resources_.size(); ++r)
        if (resources_[r].target && active_writers[r].empty() && !resources_[r].imported)
            throw Error("frame graph: target " + quoted(resources_[r].desc.name) + " is never written");

    // Kahn's algorithm over live passes; the ready set is a min-heap on declaration index, so the
    // order is deterministic and keeps declaration order wherever dependencies allow.
    std::vector<std::vector<uint32_t>> deps(pass_count), dependents(pass_count);
    std::vector<uint32_t> pending(pass_count, 0);
    for (uint32_t p = 0; p < pass_count; ++p) {
        if (!passes_[p].live) continue;
        for (uint32_t v : inputs[p])
            if (uint32_t w = version_writer[v]; w != UINT32_MAX) add_unique(deps[p], w);
        for (uint32_t w : deps[p]) dependents[w].push_back(p);
        pending[p] = uint32_t(deps[p].size());
    }
    std::priority_queue<uint32_t, std::vector<uint32_t>, std::greater<>> ready;
    for (uint32_t p = 0; p < pass_count; ++p)
        if (passes_[p].live && pending[p] == 0) ready.push(p);
    while (!ready.empty()) {
        uint32_t p = ready.top();
        ready.pop();
        order_.push_back(p);
        for (uint32_t q : dependents[p])
            if (--pending[q] == 0) ready.push(q);
    }
    uint32_t live_count = 0;
    for (const Pass& p : passes_) live_count += p.live ? 1 : 0;
    if (order_.size() != live_count) {
        // Every unscheduled pass waits on another unscheduled pass, so walking dependencies from
        // one of them must revisit a pass: the loop from its first visit is a cycle.
        std::vector<uint32_t> path;
        std::vector<int> seen(pass_count, -1);
        uint32_t p = 0;
        while (!(passes_[p].live && pending[p] > 0)) ++p;
        while (seen[p] < 0) {
            seen[p] = int(path.size());
            path.push_back(p);
            for (uint32_t w : deps[p])
                if (pending[w] > 0) { p = w; break; }
        }
        // path[i + 1] feeds path[i], and the last entry is fed by p: list producers first.
        std::string names = quoted(passes_[p].name) + " -> ";
        for (size_t i = path.size() - 1; i > size_t(seen[p]); --i) names += quoted(passes_[path[i]].name) + " -> ";
        order_.clear();
        throw Error("frame graph: cycle among passes " + names + quoted(passes_[p].name));
    }

    for (size_t r = 0; r < resources_.size(); ++r) {
        resources_[r].live = false;
        if (!resources_[r].imported)
            for (uint32_t w : active_writers[r]) resources_[r].live |= passes_[w].live;
    }
    // Reasons, for `obscura plan`.
    for (uint32_t p = 0; p < pass_count; ++p) {
        Pass& pass = passes_[p];
        if (pass.disabled) { pass.reason = pass.disabled_reason; continue; }
        if (!pass.live) { pass.reason = "no target reads its outputs"; continue; }
        pass.reason.clear();
        if (pass.side_effect) pass.reason = pass.side_effect_reason;
        for (uint32_t r : pass.writes)
            if (pass.reason.empty() && resources_[r].target) pass.reason = "writes target " + quoted(resources_[r].desc.name);
        for (uint32_t q : order_)
            if (pass.reason.empty() && std::find(deps[q].begin(), deps[q].end(), p) != deps[q].end())
                pass.reason = "read by " + quoted(passes_[q].name);
        if (pass.reason.empty()) pass.reason = "force_all";
    }
    compiled_ = true;
}

// ---- execute ------------------------------------------------------------------------------

void FrameGraph::execute() {
    if (!compiled_) compile();
    for (Pass& p : passes_) {
        p.ms = 0.0;
        p.counters.clear();
    }
    std::vector<bool> allocated(resources_.size(), false);
    int step = 0;
    for (uint32_t p : order_) {
        if (on_pass_start_) on_pass_start_(passes_[p].name, step++, int(order_.size()));
        for (uint32_t r : passes_[p].writes) {
            if (!resources_[r].live || allocated[r]) continue;
            allocated[r] = true;
            if (resources_[r].desc.allocate) resources_[r].desc.allocate();
        }
        PassContext context(*this, p);
        Stopwatch watch;
        if (passes_[p].run) passes_[p].run(context);
        passes_[p].ms = watch.ms();
    }
}

const std::string& PassContext::pass_name() const { return graph_.passes_[pass_].name; }

void PassContext::undeclared(ResourceId id, const char* verb) const {
    const std::string what = "pass " + quoted(graph_.passes_[pass_].name) + " " + verb + " " +
                             quoted(graph_.resource(id).desc.name) + " which it did not declare";
    detail::check_failed("the pass declared the resource", what.c_str(), __FILE__, __LINE__);
}
void PassContext::check_read(ResourceId id) const {
    const auto& pass = graph_.passes_[pass_];
    graph_.resource(id);
    if (!pass.declares_read(id.index) && !pass.declares_write(id.index)) undeclared(id, "reads");
}
void PassContext::check_write(ResourceId id) const {
    const auto& pass = graph_.passes_[pass_];
    graph_.resource(id);
    if (!pass.declares_write(id.index)) undeclared(id, "writes");
}
bool PassContext::declares(ResourceId id) const {
    const auto& pass = graph_.passes_[pass_];
    graph_.resource(id);
    return pass.declares_read(id.index) || pass.declares_write(id.index);
}
bool PassContext::declares_write(ResourceId id) const {
    graph_.resource(id);
    return graph_.passes_[pass_].declares_write(id.index);
}
size_t PassContext::bytes_per_pixel(ResourceId id) const {
    check_read(id);
    return graph_.resource(id).desc.bytes_per_pixel;
}
void* PassContext::payload(ResourceId id, const std::type_info& type) const {
    const auto& pass = graph_.passes_[pass_];
    const auto& r = graph_.resource(id);
    if (!pass.declares_read(id.index) && !pass.declares_write(id.index)) undeclared(id, "uses");
    if (!r.desc.payload) throw Error("pass " + quoted(pass.name) + ": resource " + quoted(r.desc.name) + " has no payload");
    if (r.payload_type && *r.payload_type != type)
        throw Error("pass " + quoted(pass.name) + ": resource " + quoted(r.desc.name) + " holds another type than requested");
    return r.desc.payload;
}
void PassContext::count_read(ResourceId id, uint64_t pixels) {
    check_read(id);
    counter("bytes_read") += uint64_t(graph_.resource(id).desc.bytes_per_pixel) * pixels;
}
void PassContext::count_write(ResourceId id, uint64_t pixels) {
    check_write(id);
    counter("bytes_written") += uint64_t(graph_.resource(id).desc.bytes_per_pixel) * pixels;
}
void PassContext::count_reads(uint64_t pixels) {
    const auto& pass = graph_.passes_[pass_];
    uint64_t bytes = 0;
    for (uint32_t r : pass.reads)
        if (!pass.declares_write(r)) bytes += graph_.resources_[r].desc.bytes_per_pixel;
    counter("bytes_read") += bytes * pixels;
}
void PassContext::count_writes(uint64_t pixels) {
    const auto& pass = graph_.passes_[pass_];
    uint64_t bytes = 0;
    for (uint32_t r : pass.writes) bytes += graph_.resources_[r].desc.bytes_per_pixel;
    counter("bytes_written") += bytes * pixels;
}
Counter& PassContext::counter(std::string_view name) {
    auto& counters = graph_.passes_[pass_].counters;
    auto it = counters.find(name);
    if (it == counters.end()) it = counters.emplace(std::string(name), Counter{}).first;
    return it->second;
}

// ---- reports ------------------------------------------------------------------------------

void FrameGraph::require_type(ResourceId id, const std::type_info& type) const {
    const Resource& r = resource(id);
    if (r.payload_type && *r.payload_type != type)
        throw Error("frame graph: resource " + quoted(r.desc.name) + " holds another type than requested");
}

void FrameGraph::require_compiled() const {
    if (!compiled_) throw Error("frame graph: not compiled (call compile() after the last declaration)");
}

bool FrameGraph::is_live(PassId id) const {
    require_compiled();
    if (!id.valid() || id.index >= passes_.size()) throw Error("frame graph: invalid pass id");
    return passes_[id.index].live;
}
bool FrameGraph::is_live(ResourceId id) const {
    require_compiled();
    return resource(id).live;
}

std::vector<std::string> FrameGraph::execution_order() const {
    require_compiled();
    std::vector<std::string> names;
    for (uint32_t p : order_) names.push_back(passes_[p].name);
    return names;
}

std::vector<PassReport> FrameGraph::pass_reports() const {
    require_compiled();
    std::vector<PassReport> out;
    for (const Pass& p : passes_) {
        PassReport rep{p.name, {}, {}, p.live, p.reason};
        for (uint32_t r : p.reads) rep.reads.push_back(resources_[r].desc.name);
        for (uint32_t r : p.writes) rep.writes.push_back(resources_[r].desc.name);
        out.push_back(std::move(rep));
    }
    return out;
}

std::vector<ResourceReport> FrameGraph::resource_reports() const {
    require_compiled();
    std::vector<ResourceReport> out;
    for (const Resource& r : resources_)
        out.push_back({r.desc.name, r.desc.type, r.desc.bytes_per_pixel, r.live, r.imported, r.target, r.desc.description});
    return out;
}

uint64_t FrameGraph::live_bytes(int width, int height) const {
    require_compiled();
    uint64_t pixels = uint64_t(std::max(width, 0)) * uint64_t(std::max(height, 0)), total = 0;
    for (const Resource& r : resources_)
        if (r.live) total += uint64_t(r.desc.bytes_per_pixel) * pixels;
    return total;
}

std::vector<PassStats> FrameGraph::stats() const {
    std::vector<PassStats> out;
    for (uint32_t p : order_) out.push_back({passes_[p].name, passes_[p].ms, passes_[p].counters});
    return out;
}

// Graphviz in Filament's colours: passes orange boxes, resources sky-blue ellipses, writes red,
// reads green; culled nodes and their edges grey and dashed; targets double-bordered.
std::string FrameGraph::to_dot() const {
    require_compiled();
    std::string s = "digraph framegraph {\n  rankdir=LR;\n  bgcolor=white;\n  node [fontname=\"Helvetica\", fontsize=10];\n";
    for (size_t p = 0; p < passes_.size(); ++p) {
        const Pass& pass = passes_[p];
        std::string label = dot_escape(pass.name) + (pass.live ? "" : "\\n(culled: " + dot_escape(pass.reason) + ")");
        s += "  P" + std::to_string(p) + " [label=\"" + label + "\", shape=box, style=" +
             (pass.live ? "filled, fillcolor=darkorange" : "\"filled,dashed\", fillcolor=lightgrey, fontcolor=grey40") + "];\n";
    }
    for (size_t r = 0; r < resources_.size(); ++r) {
        const Resource& res = resources_[r];
        bool shown_live = res.live || res.imported;
        std::string label = dot_escape(res.desc.name) + "\\n" + dot_escape(res.desc.type) +
                            (res.desc.bytes_per_pixel ? ", " + std::to_string(res.desc.bytes_per_pixel) + " B/px" : "") +
                            (res.imported ? "\\n(imported)" : "");
        s += "  R" + std::to_string(r) + " [label=\"" + label + "\", shape=" + (res.imported ? "box3d" : "ellipse") +
             (res.target ? ", peripheries=2" : "") + ", style=" +
             (shown_live ? "filled, fillcolor=skyblue" : "\"filled,dashed\", fillcolor=lightgrey, fontcolor=grey40") + "];\n";
    }
    for (size_t p = 0; p < passes_.size(); ++p) {
        const Pass& pass = passes_[p];
        std::string read_style = pass.live ? "color=darkgreen" : "color=grey, style=dashed";
        std::string write_style = pass.live ? "color=red" : "color=grey, style=dashed";
        for (uint32_t r : pass.reads)
            s += "  R" + std::to_string(r) + " -> P" + std::to_string(p) + " [" + read_style + "];\n";
        for (uint32_t r : pass.writes)
            s += "  P" + std::to_string(p) + " -> R" + std::to_string(r) + " [" + write_style + "];\n";
    }
    return s + "}\n";
}

std::string FrameGraph::to_text(int width, int height) const {
    require_compiled();
    auto join = [](const std::vector<uint32_t>& list, const std::vector<Resource>& res) {
        std::string s;
        for (uint32_t r : list) s += (s.empty() ? "" : ", ") + res[r].desc.name;
        return s.empty() ? std::string("-") : s;
    };
    auto row = [](std::string s, size_t width) { return s.size() < width ? s + std::string(width - s.size(), ' ') : s + ' '; };
    size_t name_width = 6;
    for (const Pass& p : passes_) name_width = std::max(name_width, p.name.size() + 2);
    for (const Resource& r : resources_) name_width = std::max(name_width, r.desc.name.size() + 2);

    std::string s = "passes (live in execution order, then culled):\n";
    std::vector<uint32_t> listed = order_;
    for (uint32_t p = 0; p < passes_.size(); ++p)
        if (!passes_[p].live) listed.push_back(p);
    for (uint32_t p : listed) {
        const Pass& pass = passes_[p];
        s += "  " + row(pass.live ? "live" : "culled", 8) + row(pass.name, name_width) + "reads " +
             join(pass.reads, resources_) + " | writes " + join(pass.writes, resources_) + " | " + pass.reason + "\n";
    }
    s += "resources:\n";
    for (const Resource& r : resources_) {
        std::string state = r.imported ? "imported" : (r.live ? "live" : "culled");
        s += "  " + row(state, 10) + row(r.desc.name, name_width) + row(r.desc.type, 8) +
             row(std::to_string(r.desc.bytes_per_pixel) + " B/px", 9) + (r.target ? "[target] " : "") + r.desc.description + "\n";
    }
    if (width > 0 && height > 0) {
        uint64_t bytes = live_bytes(width, height);
        char mib[32];
        std::snprintf(mib, sizeof mib, "%.2f", double(bytes) / (1024.0 * 1024.0));
        s += "live per-pixel memory at " + std::to_string(width) + "x" + std::to_string(height) + ": " +
             std::to_string(bytes) + " bytes (" + mib + " MiB)\n";
    }
    return s;
}
}  // namespace obscura
