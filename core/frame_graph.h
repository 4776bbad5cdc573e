#pragma once
// A frame graph (after Filament's FrameGraph and Frostbite's, O'Donnell GDC 2017): the renderer
// declares a frame as passes that read and write named resources, marks the resources somebody
// wants (targets), and the graph culls every pass and resource no target needs, allocates only
// what survives, and runs the rest in dependency order. Pure bookkeeping: it never sees a pixel.
//
// Semantics, chosen so that the result does not depend on the order passes were declared in:
//  * A pass that only reads R sees R after every writer of R has run.
//  * Several writers of R run in declaration order: each later writer depends on the earlier one
//    (writes may be partial, e.g. decals over the g-buffer), so keeping a later writer alive keeps
//    the earlier ones alive. A pass that reads and writes R (read-modify-write) sees R as left by
//    the writers declared before it.
//  * Culling is Filament's DependencyGraph::cull: reference counts on passes (resources written)
//    and on resource versions (readers), targets and side effects pinned, zero counts culled
//    iteratively from a stack. A resource is live when a live pass writes it.
//  * disable_pass removes a pass up front. A disabled pass's outputs must not be needed: it is an
//    Error when a target, or a pass that stays live, reads a resource the disabled pass writes.
//  * force_all keeps every pass that is not disabled (and so every resource they write).
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <typeinfo>
#include <vector>

namespace obscura {
struct ResourceId {
    uint32_t index = std::numeric_limits<uint32_t>::max();
    bool valid() const { return index != std::numeric_limits<uint32_t>::max(); }
    friend bool operator==(ResourceId, ResourceId) = default;
};
// A typed handle (Filament's FrameGraphId<T>): what create() returns and setup passes on to
// execute, which resolves it through PassContext::read/write to the T the resource holds.
template <class T> struct Handle {
    ResourceId id;
    bool valid() const { return id.valid(); }
    friend bool operator==(Handle, Handle) = default;
};
struct PassId {
    uint32_t index = std::numeric_limits<uint32_t>::max();
    bool valid() const { return index != std::numeric_limits<uint32_t>::max(); }
    friend bool operator==(PassId, PassId) = default;
};

struct ResourceDesc {
    std::string name;
    std::string type;                  // element type, e.g. "float", "float3", "uint32"
    size_t bytes_per_pixel = 0;        // 0 for resources that are not per pixel
    std::string description;
    // Called once per execute(), only when live, before its first writer. It should keep the
    // storage of the previous execute() when nothing changed (Plane::resize), as Filament's
    // resource allocator caches textures: no allocation inside a warm frame.
    std::function<void()> allocate;
    void* payload = nullptr;           // what PassContext::get<T>() returns; may also be set by allocate
};

// A pass's counter: integers stay exact; once a double is added the counter is a real number.
struct Counter {
    uint64_t integer = 0;
    double real = 0.0;
    bool has_real = false;
    template <std::integral I> Counter& operator+=(I v) { integer += uint64_t(v); return *this; }
    template <std::floating_point F> Counter& operator+=(F v) { real += double(v); has_real = true; return *this; }
    double value() const { return double(integer) + real; }
};

class FrameGraph;

// Handed to a pass's setup function to declare what it touches.
class PassBuilder {
public:
    ResourceId read(ResourceId id);
    ResourceId read(std::string_view name);
    ResourceId write(ResourceId id);
    ResourceId write(std::string_view name);
    template <class T> Handle<T> read(Handle<T> h) { read(h.id); return h; }
    template <class T> Handle<T> write(Handle<T> h) { write(h.id); return h; }
    // The pass does something outside the graph (writes a file, fills stats), so it is never culled.
    void side_effect(std::string why = "side effect");

private:
    friend class FrameGraph;
    PassBuilder(FrameGraph& graph, uint32_t pass) : graph_(graph), pass_(pass) {}
    FrameGraph& graph_;
    uint32_t pass_;
};

// Handed to a pass's execute function: checked access to the resources it declared, and counters.
// Using a resource the pass did not declare is a programmer error (the setup and the body of the
// pass disagree, and culling would be wrong): OBSCURA_CHECK fails, naming the pass and resource,
// in every build.
class PassContext {
public:
    const std::string& pass_name() const;
    // Check failure "pass 'X' reads 'Y' which it did not declare" (resp. writes) when undeclared.
    // Reading what the pass writes is allowed (it may read back its own output).
    void check_read(ResourceId id) const;
    void check_write(ResourceId id) const;
    bool declares(ResourceId id) const;        // read or write
    bool declares_write(ResourceId id) const;
    // The payload of a resource the pass declared, as T: read() for a declared read or write,
    // write() for a declared write only. Error when there is no payload, or when it was set for
    // another type.
    template <class T> const T& read(Handle<T> h) const {
        check_read(h.id);
        return *static_cast<const T*>(payload(h.id, typeid(T)));
    }
    template <class T> T& write(Handle<T> h) const {
        check_write(h.id);
        return *static_cast<T*>(payload(h.id, typeid(T)));
    }
    // Untyped-handle access, for either kind of declaration.
    template <class T> T& get(ResourceId id) const { return *static_cast<T*>(payload(id, typeid(T))); }
    template <class T> T& get(std::string_view name) const;
    // Bytes per pixel of a resource the pass declared (for the modelled traffic counters).
    size_t bytes_per_pixel(ResourceId id) const;
    // The modelled traffic, from the declarations: counter "bytes_read" (resp. "bytes_written")
    // grows by the resource's bytes per pixel times the pixels the pass touched in it. The plural
    // forms count every per-pixel resource the pass declared as read and does not write (resp.
    // every one it writes) over the same pixels.
    void count_read(ResourceId id, uint64_t pixels);
    void count_write(ResourceId id, uint64_t pixels);
    void count_reads(uint64_t pixels);
    void count_writes(uint64_t pixels);
    template <class T> void count_read(Handle<T> h, uint64_t pixels) { count_read(h.id, pixels); }
    template <class T> void count_write(Handle<T> h, uint64_t pixels) { count_write(h.id, pixels); }
    Counter& counter(std::string_view name);

private:
    friend class FrameGraph;
    PassContext(FrameGraph& graph, uint32_t pass) : graph_(graph), pass_(pass) {}
    void* payload(ResourceId id, const std::type_info& type) const;
    [[noreturn]] void undeclared(ResourceId id, const char* verb) const;
    FrameGraph& graph_;
    uint32_t pass_;
};

struct PassReport {
    std::string name;
    std::vector<std::string> reads, writes;
    bool live = false;
    std::string reason;  // why live ("writes target 'beauty'") or why culled
};
struct ResourceReport {
    std::string name, type;
    size_t bytes_per_pixel = 0;
    bool live = false, imported = false, target = false;
    std::string description;
};
struct PassStats {
    std::string name;
    double ms = 0.0;
    std::map<std::string, Counter, std::less<>> counters;
};

class FrameGraph {
public:
    using Setup = std::function<void(PassBuilder&)>;
    using Execute = std::function<void(PassContext&)>;

    // Per-frame storage the graph allocates (through desc.allocate) only when live.
    ResourceId create(ResourceDesc desc);
    // Something that already exists (the scene, a caller's image): never allocated, always readable.
    ResourceId import_resource(ResourceDesc desc);
    // Typed payload, so that get<U>() with the wrong U is an Error rather than a bad cast.
    template <class T> void set_payload(ResourceId id, T* object) {
        set_payload(id, const_cast<void*>(static_cast<const void*>(object)), &typeid(T));
    }
    // create / import_resource with a typed payload.
    template <class T> Handle<T> create(ResourceDesc desc, T* payload) {
        ResourceId id = create(std::move(desc));
        set_payload(id, payload);
        return {id};
    }
    template <class T> Handle<T> import_resource(ResourceDesc desc, T* payload) {
        ResourceId id = import_resource(std::move(desc));
        set_payload(id, payload);
        return {id};
    }
    // The handle of a resource by name; Error when there is none or it holds another type.
    template <class T> Handle<T> handle(std::string_view name) const {
        ResourceId id = find(name);
        require_type(id, typeid(T));
        return {id};
    }
    void set_payload(ResourceId id, void* object, const std::type_info* type = nullptr);
    ResourceId find(std::string_view name) const;  // Error when there is no such resource

    // Calls setup now (as Filament does), so the declarations are known when add_pass returns.
    PassId add_pass(std::string name, const Setup& setup, Execute execute);
    void disable_pass(std::string_view name, std::string reason);
    void mark_target(ResourceId id);
    void mark_target(std::string_view name);
    void set_force_all(bool on) { force_all_ = on; compiled_ = false; }
    // Called before each live pass runs (name, index in execution order, count): progress display.
    void set_pass_start_callback(std::function<void(const std::string&, int, int)> f) { on_pass_start_ = std::move(f); }

    // Culls, validates and orders; Error on a read nothing writes, a needed disabled pass, a cycle.
    void compile();
    // Compiles if needed, then allocates live resources and runs live passes in order. A pass that
    // throws stops the frame; the exception propagates and the graph may be executed again.
    void execute();

    bool is_live(PassId id) const;
    bool is_live(ResourceId id) const;
    std::vector<std::string> execution_order() const;
    std::vector<PassReport> pass_reports() const;       // declaration order
    std::vector<ResourceReport> resource_reports() const;  // declaration order
    // Sum of bytes_per_pixel * width * height over live resources the graph allocates.
    uint64_t live_bytes(int width, int height) const;
    std::vector<PassStats> stats() const;  // live passes in execution order, after execute()
    std::string to_dot() const;
    std::string to_text(int width = 0, int height = 0) const;

private:
    friend class PassBuilder;
    friend class PassContext;
    struct Resource {
        ResourceDesc desc;
        const std::type_info* payload_type = nullptr;
        bool imported = false, target = false, live = false;
        std::vector<uint32_t> writers;  // passes, in declaration order
    };
    struct Pass {
        std::string name;
        Execute run;
        std::vector<uint32_t> reads, writes;
        bool side_effect = false, disabled = false, live = false;
        std::string side_effect_reason, disabled_reason, reason;
        double ms = 0.0;
        std::map<std::string, Counter, std::less<>> counters;
        bool declares_read(uint32_t r) const;
        bool declares_write(uint32_t r) const;
    };
    ResourceId add_resource(ResourceDesc desc, bool imported);
    const Resource& resource(ResourceId id) const;
    void require_compiled() const;
    void require_type(ResourceId id, const std::type_info& type) const;

    std::vector<Resource> resources_;
    std::vector<Pass> passes_;
    std::vector<uint32_t> order_;
    bool force_all_ = false, compiled_ = false;
    std::function<void(const std::string&, int, int)> on_pass_start_;
};

template <class T> T& PassContext::get(std::string_view name) const { return get<T>(graph_.find(name)); }
}  // namespace obscura
