#include "core/file_io.h"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <fcntl.h>
#include <unistd.h>

#include "core/error.h"

namespace obscura {
namespace {
// Temporaries being written, kept in fixed storage so the signal handler can read them
// without allocating (unlink and _exit are async-signal-safe).
constexpr int kSlots = 16;
constexpr int kPathMax = 4096;
char g_temp_paths[kSlots][kPathMax];
std::atomic<bool> g_slot_used[kSlots];
std::mutex g_slot_mutex;

int claim_slot(const std::string& path) {
    std::lock_guard lock(g_slot_mutex);
    if (path.size() + 1 > size_t(kPathMax)) return -1;
    for (int i = 0; i < kSlots; ++i)
        if (!g_slot_used[i].load()) {
            std::memcpy(g_temp_paths[i], path.c_str(), path.size() + 1);
            g_slot_used[i].store(true);
            return i;
        }
    return -1;
}
void release_slot(int i) {
    if (i >= 0) g_slot_used[i].store(false);
}
extern "C" void remove_temporaries_and_exit(int sig) {
    for (int i = 0; i < kSlots; ++i)
        if (g_slot_used[i].load()) unlink(g_temp_paths[i]);
    const char msg[] = "\nobscura: interrupted; no partial output was left\n";
    ssize_t ignored = write(2, msg, sizeof msg - 1);
    (void)ignored;
    _exit(128 + sig);
}
}  // namespace

void install_interrupt_cleanup() {
    static std::once_flag once;
    std::call_once(once, [] {
        struct sigaction sa {};
        sa.sa_handler = remove_temporaries_and_exit;
        sigemptyset(&sa.sa_mask);
        sigaction(SIGINT, &sa, nullptr);
        sigaction(SIGTERM, &sa, nullptr);
    });
}

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write_to) {
    std::string temp = path + ".tmp-" + std::to_string(getpid());
    int slot = claim_slot(temp);
    try {
        write_to(temp);
    } catch (const std::exception& e) {
        std::remove(temp.c_str());
        release_slot(slot);
        throw Error(path + ": could not write: " + e.what());
    }
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
        int err = errno;
        std::remove(temp.c_str());
        release_slot(slot);
        throw Error(path + ": could not write: " + std::strerror(err));
    }
    release_slot(slot);
}

void write_file_bytes(const std::string& path, const void* data, size_t size) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) throw Error(std::strerror(errno));
    const char* p = static_cast<const char*>(data);
    size_t done = 0;
    while (done < size) {
        const ssize_t n = ::write(fd, p + done, size - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int err = n < 0 ? errno : EIO;
            ::close(fd);
            throw Error(std::strerror(err));
        }
        done += size_t(n);
    }
    if (::close(fd) != 0) throw Error(std::strerror(errno));
}

void write_text_file(const std::string& path, std::string_view text) {
    write_atomically(path, [&](const std::string& temp) { write_file_bytes(temp, text.data(), text.size()); });
}

void ensure_output_dir(const std::string& dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw Error(dir + ": output folder exists and is not a folder");
    fs::create_directories(dir, ec);
    if (ec) throw Error(dir + ": cannot create output folder: " + ec.message());
    if (access(dir.c_str(), W_OK) != 0) throw Error(dir + ": output folder is not writable: " + std::strerror(errno));
}
}  // namespace obscura
