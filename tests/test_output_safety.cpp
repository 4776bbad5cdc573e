// Outputs are written whole or not at all (core/file_io.h): into a full file system a command
// fails with a clear error and exit status 2 and leaves no partial file; a SIGINT or SIGTERM
// during `obscura study` or `obscura profile` (or in the middle of any write) leaves no partial
// or temporary file and a non-zero exit status.
//
// A full file system is a small tmpfs the test mounts (it needs root, or CAP_SYS_ADMIN; elsewhere
// those tests skip, saying why); a write to /dev/full (ENOSPC on every write) covers the same path
// without privileges.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"
#include "test_support.h"

extern char** environ;

namespace fs = std::filesystem;

namespace {

const std::string kObscura = OBSCURA_BINARY_DIR "/bin/obscura";

fs::path fresh_dir(const std::string& tag) {
    const fs::path dir = fs::temp_directory_path() / ("obscura_output_test_" + tag + "_" + std::to_string(getpid()) + "_" +
                                                      std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(dir);
    return dir;
}

std::string read_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

// Every file under dir is complete: no temporary ("NAME.tmp-PID"), every PNG ends with its IEND
// chunk, every EXR reads back whole, every JSON parses. Returns how many files were checked.
int expect_no_partial_files(const fs::path& dir) {
    int files = 0;
    if (!fs::exists(dir)) return 0;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        ++files;
        const std::string name = e.path().filename().string(), path = e.path().string();
        EXPECT_EQ(name.find(".tmp-"), std::string::npos) << "a temporary file was left: " << path;
        const std::string ext = e.path().extension().string();
        if (ext == ".png") {
            const std::string bytes = read_text(e.path());
            const std::string iend("IEND\xae\x42\x60\x82", 8);
            EXPECT_TRUE(bytes.size() > 8 && bytes.compare(bytes.size() - 8, 8, iend) == 0) << "a truncated PNG: " << path;
        } else if (ext == ".exr") {
            auto in = OIIO::ImageInput::open(path);
            EXPECT_TRUE(in) << "an unreadable EXR: " << path;
            if (!in) continue;
            const OIIO::ImageSpec& spec = in->spec();
            std::vector<float> pixels(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
            EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data())) << "a truncated EXR: " << path;
        } else if (ext == ".json") {
            EXPECT_FALSE(nlohmann::json::parse(read_text(e.path()), nullptr, false).is_discarded()) << "a truncated JSON: " << path;
        }
    }
    return files;
}

// Starts obscura with `args`, stdout and stderr to files; returns its pid.
pid_t spawn_obscura(const std::vector<std::string>& args, const fs::path& out_file, const fs::path& err_file) {
    std::vector<std::string> all = {kObscura};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, kObscura.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    return rc == 0 ? pid : -1;
}

// Runs obscura to the end; returns its exit status (-1 if it did not exit normally).
int run_obscura(const std::vector<std::string>& args, const fs::path& scratch, std::string& err) {
    const pid_t pid = spawn_obscura(args, scratch / "stdout.txt", scratch / "stderr.txt");
    if (pid < 0) return -1;
    int status = 0;
    waitpid(pid, &status, 0);
    err = read_text(scratch / "stderr.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A tmpfs of `bytes` mounted on a fresh folder for the test's lifetime.
class SmallFileSystem : public ::testing::Test {
  protected:
    void SetUp() override {
        scratch_ = fresh_dir("scratch");
        mount_ = fresh_dir("tmpfs");
        const std::string options = "size=" + std::to_string(kBytes);
        if (::mount("tmpfs", mount_.c_str(), "tmpfs", 0, options.c_str()) != 0) {
            const std::string why = std::strerror(errno);
            OBSCURA_SKIP_FOR_LACK_OF("root", "cannot mount a small tmpfs (" << why
                                                 << "; needs root or CAP_SYS_ADMIN), so the full-file-system cases are not run here");
        }
        mounted_ = true;
    }
    void TearDown() override {
        if (mounted_) ::umount2(mount_.c_str(), MNT_DETACH);
        std::error_code ec;
        fs::remove_all(mount_, ec);
        fs::remove_all(scratch_, ec);
    }
    // Takes every free block of the tmpfs, so that no output file can be written at all.
    void fill() {
        std::ofstream f(mount_ / "filler", std::ios::binary);
        const std::string block(4096, 'x');
        for (int i = 0; i < 2 * int(kBytes / 4096) && f.write(block.data(), std::streamsize(block.size())); ++i) {}
        f.flush();
    }
    static constexpr uint64_t kBytes = 64 * 1024;
    fs::path scratch_, mount_;
    bool mounted_ = false;
};

TEST_F(SmallFileSystem, RenderTooLargeForItFailsWithExit2AndNoPartialFile) {
    const fs::path out = mount_ / "out";
    std::string err;
    // beauty.exr alone (320x180, 4 float channels) is larger than the whole 64 KiB.
    EXPECT_EQ(run_obscura({"render", "builtin:cornell", "--size", "320x180", "--buffers", "--quiet", "--out", out.string()}, scratch_, err), 2);
    EXPECT_NE(err.find("could not write"), std::string::npos) << err;
    EXPECT_NE(err.find("No space left on device"), std::string::npos) << err;
    EXPECT_NE(err.find(out.string() + "/beauty.exr"), std::string::npos) << "the message names the file: " << err;
    expect_no_partial_files(out);
}

TEST_F(SmallFileSystem, EveryCommandFailsCleanlyWhenNothingFits) {
    fill();
    std::string err;
    const std::vector<std::vector<std::string>> commands = {
        {"render", "builtin:cornell", "--size", "32x18", "--quiet"},
        {"render", "builtin:cornell", "--size", "32x18", "--quiet", "--buffers", "--inspect"},
        {"profile", "builtin:cornell", "--size", "8x8", "--lights", "1", "--runs", "1", "--quiet"},
        {"study", "builtin:cornell", "--size", "8x8", "--methods", "crytek", "--samples", "4", "--reference-samples", "16",
         "--runs", "1", "--quiet"},
    };
    for (size_t i = 0; i < commands.size(); ++i) {
        std::vector<std::string> args = commands[i];
        const fs::path out = mount_ / ("out" + std::to_string(i));
        args.insert(args.end(), {"--out", out.string()});
        EXPECT_EQ(run_obscura(args, scratch_, err), 2) << args[0] << ": " << err;
        EXPECT_NE(err.find("could not write"), std::string::npos) << args[0] << ": " << err;
        EXPECT_TRUE(err.find("No space left") != std::string::npos || err.find("no space left") != std::string::npos) << err;
        EXPECT_EQ(expect_no_partial_files(out), 0) << args[0] << ": nothing fits, so no file may exist";
    }
}

TEST_F(SmallFileSystem, WriteTextFileIntoAFullFileSystemThrowsAndLeavesNothing) {
    fill();
    const fs::path path = mount_ / "stats.json";
    try {
        obscura::write_text_file(path.string(), std::string(100000, 'x'));
        ADD_FAILURE() << "the write into a full file system succeeded";
    } catch (const obscura::Error& e) {
        const std::string what = e.what();
        EXPECT_EQ(what.rfind(path.string() + ": could not write: ", 0), 0u) << what;
        EXPECT_NE(what.find("No space left on device"), std::string::npos) << what;
    }
    EXPECT_FALSE(fs::exists(path));
    EXPECT_EQ(expect_no_partial_files(mount_), 1) << "only the filler may be there";
}

// The same failure without a mount: the temporary's name is known in-process (PATH.tmp-PID), so
// it is made a link to /dev/full, where every write fails with ENOSPC.
TEST(OutputSafety, AWriteThatRunsOutOfSpaceLeavesNoFile) {
    const fs::path dir = fresh_dir("devfull");
    const fs::path path = dir / "profile.csv";
    const fs::path temp = dir / ("profile.csv.tmp-" + std::to_string(getpid()));
    fs::create_symlink("/dev/full", temp);
    try {
        obscura::write_text_file(path.string(), std::string(100000, 'x'));
        ADD_FAILURE() << "a write to /dev/full succeeded";
    } catch (const obscura::Error& e) {
        EXPECT_NE(std::string(e.what()).find(path.string() + ": could not write: No space left on device"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(fs::symlink_status(path)));
    EXPECT_FALSE(fs::exists(fs::symlink_status(temp))) << "the temporary was left";
    fs::remove_all(dir);
}

// A signal in the middle of a write: a child process writes half a file into the temporary and
// raises the signal itself, so the signal lands exactly mid-write every time.
TEST(OutputSafety, SigintOrSigtermInTheMiddleOfAWriteRemovesTheTemporary) {
    for (int sig : {SIGINT, SIGTERM}) {
        const fs::path dir = fresh_dir("midwrite");
        const fs::path path = dir / "beauty.png";
        const pid_t pid = fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            obscura::install_interrupt_cleanup();
            obscura::write_atomically(path.string(), [&](const std::string& temp) {
                FILE* f = std::fopen(temp.c_str(), "wb");
                if (!f) _exit(3);
                std::fwrite("half a file", 1, 11, f);
                std::fflush(f);
                std::raise(sig);
                _exit(4);  // not reached: the handler exits
            });
            _exit(5);
        }
        int status = 0;
        waitpid(pid, &status, 0);
        ASSERT_TRUE(WIFEXITED(status)) << "the handler should exit, not die by the signal";
        EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
        EXPECT_EQ(expect_no_partial_files(dir), 0) << "signal " << sig;
        EXPECT_FALSE(fs::exists(path));
        fs::remove_all(dir);
    }
}

// study and profile interrupted while they render and write: started as real subprocesses, sent
// the signal once they have visibly begun (study: its first per-run image is on disk, so it is in
// the middle of writing its outputs; profile: its first configuration is timed), then checked.
TEST(OutputSafety, SigintOrSigtermDuringStudyOrProfileLeavesNoPartialOutput) {
    struct Command {
        std::vector<std::string> args;
        std::string started;  // "runs/": a file exists in out/runs; else text on stderr
    };
    const std::vector<Command> commands = {
        {{"study", "builtin:colonnade", "--size", "160x90", "--reference-samples", "64", "--runs", "1", "--threads", "2"}, "runs/"},
        {{"profile", "builtin:spheres", "--size", "160x90", "--lights", "1,4,16,64,256", "--runs", "3", "--threads", "2"}, "[  1/"},
    };
    for (const Command& c : commands)
        for (int sig : {SIGINT, SIGTERM}) {
            const fs::path scratch = fresh_dir("signal");
            const fs::path out = scratch / "out";
            std::vector<std::string> args = c.args;
            args.insert(args.end(), {"--out", out.string()});
            const pid_t pid = spawn_obscura(args, scratch / "stdout.txt", scratch / "stderr.txt");
            ASSERT_GT(pid, 0);
            bool started = false, exited = false;
            int status = 0;
            for (int k = 0; k < 6000 && !started && !exited; ++k) {  // up to 10 minutes on a loaded machine
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
                if (waitpid(pid, &status, WNOHANG) == pid) exited = true;
                std::error_code ec;
                started = c.started == "runs/" ? (fs::exists(out / "runs", ec) && !fs::is_empty(out / "runs", ec))
                                               : read_text(scratch / "stderr.txt").find(c.started) != std::string::npos;
            }
            const std::string what = c.args[0] + " signal " + std::to_string(sig);
            ASSERT_FALSE(exited) << what << ": finished before it could be interrupted: " << read_text(scratch / "stderr.txt");
            ASSERT_TRUE(started) << what;
            kill(pid, sig);
            waitpid(pid, &status, 0);
            ASSERT_TRUE(WIFEXITED(status)) << what;
            EXPECT_EQ(WEXITSTATUS(status), 128 + sig) << what;
            EXPECT_NE(read_text(scratch / "stderr.txt").find("interrupted; no partial output was left"), std::string::npos) << what;
            const int files = expect_no_partial_files(out);
            if (c.started == "runs/") {
                EXPECT_GE(files, 1) << what << ": the complete files written before the signal stay";
            }
            std::error_code ec;
            fs::remove_all(scratch, ec);
        }
}
}  // namespace
