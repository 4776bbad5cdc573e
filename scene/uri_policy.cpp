#include "scene/uri_policy.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/error.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

std::atomic<bool> g_allow_external{false};

const char* kind_of(mode_t mode) {
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISDIR(mode)) return "a folder";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
}

// Closes the descriptor on every path out of read_regular_file.
struct Fd {
    int fd;
    ~Fd() {
        if (fd >= 0) ::close(fd);
    }
};
}  // namespace

void set_allow_external_uris(bool allow) { g_allow_external.store(allow); }
bool allow_external_uris() { return g_allow_external.load(); }

bool resolve_scene_uri(const std::string& scene_file, const std::string& decoded_uri, std::string& path, std::string& why) {
    fs::path dir = fs::path(scene_file).parent_path();
    if (dir.empty()) dir = ".";
    const fs::path uri(decoded_uri);
    const fs::path candidate = uri.is_absolute() ? uri : dir / uri;
    if (!allow_external_uris()) {
        // Compared after following symlinks, so neither ".." nor a link can lead out of the folder.
        std::error_code ec;
        const fs::path root = fs::weakly_canonical(fs::absolute(dir, ec), ec);
        const fs::path target = fs::weakly_canonical(fs::absolute(candidate, ec), ec);
        if (ec) {
            why = "cannot be resolved: " + ec.message();
            return false;
        }
        const fs::path rel = target.lexically_relative(root);
        if (rel.empty() || *rel.begin() == "..") {
            why = std::string(uri.is_absolute() ? "is an absolute path" : "leads") +
                  " outside the scene's folder (pass --allow-external-uris to read it)";
            return false;
        }
    }
    path = candidate.string();
    return true;
}

namespace {
// Opens path once for reading. O_NONBLOCK: opening a FIFO without a writer returns at once
// instead of waiting; the fstat on the descriptor then refuses it (and a device or folder), so
// nothing but a regular file is read.
int open_for_reading(const std::string& path, std::string& why) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) why = errno == ENOENT ? std::string("does not exist") : std::string("cannot be opened: ") + std::strerror(errno);
    return fd;
}

// Whether the file open on fd lies inside the folder `root` (canonical): the kernel's own name
// for what was opened (/proc/self/fd/N), so a symlink swapped after any earlier check of the
// path cannot lead the read elsewhere.
bool opened_inside(int fd, const fs::path& root, std::string& why) {
    std::error_code ec;
    const fs::path opened = fs::read_symlink("/proc/self/fd/" + std::to_string(fd), ec);
    if (ec) {
        why = "cannot be checked against the scene's folder (/proc/self/fd: " + ec.message() + ")";
        return false;
    }
    const fs::path rel = opened.lexically_relative(root);
    if (rel.empty() || *rel.begin() == "..") {
        why = "leads outside the scene's folder, to " + opened.string() + " (pass --allow-external-uris to read it)";
        return false;
    }
    return true;
}

// fstat of the open descriptor, then at most max_bytes of it into out.
FileRead read_open_file(int fd, uint64_t max_bytes, uint64_t refuse_above, std::vector<uint8_t>& out) {
    FileRead r;
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        r.why = std::string("cannot be examined: ") + std::strerror(errno);
        return r;
    }
    if (!S_ISREG(st.st_mode)) {
        r.why = std::string("is ") + kind_of(st.st_mode) + ", not a regular file";
        return r;
    }
    r.file_size = uint64_t(st.st_size);
    if (r.file_size > refuse_above) {
        r.why = "is " + std::to_string(r.file_size) + " bytes, more than the " + std::to_string(refuse_above) +
                " a scene may read from one file";
        return r;
    }
    const size_t n = size_t(std::min(r.file_size, max_bytes));
    out.resize(n);
    size_t got = 0;
    while (got < n) {
        const ssize_t k = ::read(fd, out.data() + got, n - got);
        if (k < 0 && errno == EINTR) continue;
        if (k < 0) {
            r.why = std::string("cannot be read: ") + std::strerror(errno);
            out.clear();
            return r;
        }
        if (k == 0) break;  // the file shrank since fstat
        got += size_t(k);
    }
    out.resize(got);
    r.ok = true;
    return r;
}

std::atomic<void (*)(const std::string&)> g_before_open{nullptr};
}  // namespace

void set_before_scene_resource_open(void (*hook)(const std::string& path)) { g_before_open.store(hook); }

FileRead read_regular_file(const std::string& path, uint64_t max_bytes, uint64_t refuse_above, std::vector<uint8_t>& out) {
    FileRead r;
    out.clear();
    Fd f{open_for_reading(path, r.why)};
    if (f.fd < 0) return r;
    return read_open_file(f.fd, max_bytes, refuse_above, out);
}

FileRead read_scene_resource(const std::string& scene_file, const std::string& decoded_uri, uint64_t max_bytes,
                             uint64_t refuse_above, std::vector<uint8_t>& out) {
    FileRead r;
    out.clear();
    std::string path;
    // The path's own check gives the plain message for ".." and absolute paths (and refuses a
    // device outside before it is opened); what decides is the check of the opened file below.
    if (!resolve_scene_uri(scene_file, decoded_uri, path, r.why)) return r;
    if (auto hook = g_before_open.load()) hook(path);
    Fd f{open_for_reading(path, r.why)};
    if (f.fd < 0) return r;
    if (!allow_external_uris()) {
        fs::path dir = fs::path(scene_file).parent_path();
        if (dir.empty()) dir = ".";
        std::error_code ec;
        const fs::path root = fs::canonical(dir, ec);
        if (ec) {
            r.why = "cannot be resolved: " + ec.message();
            return r;
        }
        if (!opened_inside(f.fd, root, r.why)) return r;
    }
    return read_open_file(f.fd, max_bytes, refuse_above, out);
}

void require_regular_scene_file(const std::string& path) {
    Fd f{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
    if (f.fd < 0) {
        if (errno == ENOENT) fail(path, "no such file");
        fail(path, std::string("cannot be opened: ") + std::strerror(errno));
    }
    struct stat st {};
    if (::fstat(f.fd, &st) != 0) fail(path, std::string("cannot be examined: ") + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) fail(path, "is a folder, not a scene file");
    if (!S_ISREG(st.st_mode)) fail(path, std::string("is ") + kind_of(st.st_mode) + ", not a regular file (scenes are read only from regular files)");
    if (uint64_t(st.st_size) > kMaxSceneFileBytes)
        fail(path, "is " + std::to_string(st.st_size) + " bytes, more than the 2 GiB a scene file may have");
}
}  // namespace obscura
