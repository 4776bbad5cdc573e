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

FileRead read_regular_file(const std::string& path, uint64_t max_bytes, uint64_t refuse_above, std::vector<uint8_t>& out) {
    FileRead r;
    out.clear();
    // O_NONBLOCK: opening a FIFO without a writer returns at once instead of waiting; the fstat on
    // the descriptor then refuses it (and a device or folder), so nothing but a regular file is read.
    Fd f{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
    if (f.fd < 0) {
        r.why = errno == ENOENT ? std::string("does not exist") : std::string("cannot be opened: ") + std::strerror(errno);
        return r;
    }
    struct stat st {};
    if (::fstat(f.fd, &st) != 0) {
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
        const ssize_t k = ::read(f.fd, out.data() + got, n - got);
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

FileRead read_scene_resource(const std::string& scene_file, const std::string& decoded_uri, uint64_t max_bytes,
                             uint64_t refuse_above, std::vector<uint8_t>& out) {
    FileRead r;
    std::string path;
    if (!resolve_scene_uri(scene_file, decoded_uri, path, r.why)) {
        out.clear();
        return r;
    }
    return read_regular_file(path, max_bytes, refuse_above, out);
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
