// The obscura command line, run as a separate process: outputs, exit codes, error messages,
// determinism across thread counts and clean interruption. Every render is tiny (64x48) except
// the one that is interrupted on purpose. And its flags read in-process (apps/cli/), where every
// subcommand must take a shared setting by the same rule.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "apps/cli/profile_command.h"
#include "apps/cli/render_command.h"
#include "apps/cli/study_command.h"
#include "core/image_io.h"
#include "frame/scene_effects.h"
#include "scene/scene.h"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
const std::string kObscura = OBSCURA_BINARY_DIR "/bin/obscura";

std::string read_file(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

struct Result {
    int status = -1;     // exit status, or 128 + signal
    std::string output;  // stdout and stderr together
};

class Cli : public ::testing::Test {
protected:
    fs::path dir;
    void SetUp() override {
        ASSERT_TRUE(fs::exists(kObscura)) << kObscura << " is not built";
        dir = fs::temp_directory_path() / ("obscura_test_cli_" + std::to_string(getpid()) + "_" +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }
    std::string path(const std::string& name) const { return (dir / name).string(); }

    // Starts obscura with `args` (no shell: arguments are passed as they are), stdout and stderr
    // both going to `log`. Returns the pid, or -1 after a test failure.
    pid_t start(const std::vector<std::string>& args, const std::string& log) {
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_adddup2(&actions, 1, 2);
        std::vector<std::string> all = {kObscura};
        all.insert(all.end(), args.begin(), args.end());
        std::vector<char*> argv;
        for (std::string& a : all) argv.push_back(a.data());
        argv.push_back(nullptr);
        pid_t pid = 0;
        int rc = posix_spawn(&pid, kObscura.c_str(), &actions, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        if (rc != 0) {
            ADD_FAILURE() << "posix_spawn failed: " << std::strerror(rc);
            return -1;
        }
        return pid;
    }
    Result run(const std::vector<std::string>& args) { return run_all({args}).front(); }
    // Runs several independent command lines at once (each process takes a while to start on a
    // busy machine), each with its own log; results in the same order.
    std::vector<Result> run_all(const std::vector<std::vector<std::string>>& commands) {
        std::vector<pid_t> pids;
        std::vector<Result> results(commands.size());
        for (size_t i = 0; i < commands.size(); ++i) pids.push_back(start(commands[i], path("log" + std::to_string(i) + ".txt")));
        for (size_t i = 0; i < commands.size(); ++i) {
            if (pids[i] < 0) continue;
            results[i].status = wait_for(pids[i]);
            results[i].output = read_file(path("log" + std::to_string(i) + ".txt"));
        }
        return results;
    }
    static int wait_for(pid_t pid) {
        int st = 0;
        while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {}
        if (WIFEXITED(st)) return WEXITSTATUS(st);
        if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
        return -1;
    }
    // Files in `d` whose name contains ".tmp-".
    static std::vector<std::string> temporaries(const fs::path& d) {
        std::vector<std::string> out;
        std::error_code ec;
        for (const auto& e : fs::recursive_directory_iterator(d, ec))
            if (e.path().filename().string().find(".tmp-") != std::string::npos) out.push_back(e.path().string());
        return out;
    }
};

const std::vector<std::string> kSmall = {"--size", "64x48", "--quiet"};
std::vector<std::string> args(std::vector<std::string> a, const std::vector<std::string>& more = kSmall) {
    a.insert(a.end(), more.begin(), more.end());
    return a;
}
bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

const std::vector<std::string> kAllChannels = {"Z",          "P.X",        "P.Y",        "P.Z",        "N.X",
                                               "N.Y",        "N.Z",        "albedo.R",   "albedo.G",   "albedo.B",
                                               "specular.R", "specular.G", "specular.B", "shininess",  "id",
                                               "overdraw"};
}  // namespace

TEST_F(Cli, RenderWritesBeautyAndStats) {
    std::string out = path("out");
    Result r = run(args({"render", "builtin:cornell", "--out", out}));
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* f : {"beauty.exr", "beauty.png", "stats.json"}) EXPECT_TRUE(fs::is_regular_file(out + "/" + f)) << f;
    EXPECT_FALSE(fs::exists(out + "/buffers.exr")) << "buffers.exr without --buffers";
    EXPECT_TRUE(temporaries(out).empty());

    json stats = json::parse(read_file(out + "/stats.json"));
    for (const char* key : {"scene", "width", "height", "threads", "triangles", "gbuffer_bytes", "passes"})
        EXPECT_TRUE(stats.contains(key)) << key;
    EXPECT_EQ(stats["scene"], "builtin:cornell");
    EXPECT_EQ(stats["width"], 64);
    EXPECT_EQ(stats["height"], 48);
    EXPECT_GE(stats["threads"].get<int>(), 1);
    EXPECT_GT(stats["triangles"].get<long>(), 0);
    EXPECT_GT(stats["gbuffer_bytes"].get<long>(), 0);
    ASSERT_TRUE(stats["passes"].is_array());
    ASSERT_FALSE(stats["passes"].empty());
    std::set<std::string> names;
    for (const json& p : stats["passes"]) {
        ASSERT_TRUE(p.contains("name") && p["name"].is_string()) << p.dump();
        ASSERT_TRUE(p.contains("ms") && p["ms"].is_number()) << p.dump();
        EXPECT_GE(p["ms"].get<double>(), 0.0);
        names.insert(p["name"].get<std::string>());
    }
    EXPECT_EQ(names.size(), stats["passes"].size()) << "pass names repeat";

    obscura::ExrImage beauty = obscura::read_exr(out + "/beauty.exr");
    EXPECT_EQ(beauty.width, 64);
    EXPECT_EQ(beauty.height, 48);
    for (const char* c : {"R", "G", "B"}) ASSERT_TRUE(beauty.channels.count(c)) << c;
    std::string png = read_file(out + "/beauty.png");
    ASSERT_GT(png.size(), 24u);
    EXPECT_EQ(png.substr(1, 3), "PNG");
    uint32_t w = 0, h = 0;  // IHDR, big-endian
    for (int k = 0; k < 4; ++k) {
        w = (w << 8) | uint8_t(png[size_t(16 + k)]);
        h = (h << 8) | uint8_t(png[size_t(20 + k)]);
    }
    EXPECT_EQ(w, 64u);
    EXPECT_EQ(h, 48u);
}

TEST_F(Cli, BuffersWritesEveryChannel) {
    std::string out = path("out");
    Result r = run(args({"render", "builtin:cornell", "--buffers", "--out", out}));
    ASSERT_EQ(r.status, 0) << r.output;
    obscura::ExrImage b = obscura::read_exr(out + "/buffers.exr");
    EXPECT_EQ(b.width, 64);
    EXPECT_EQ(b.height, 48);
    for (const std::string& c : kAllChannels) {
        ASSERT_TRUE(b.channels.count(c)) << "buffers.exr has no channel " << c;
        EXPECT_EQ(b.channels[c].size(), 64u * 48u);
    }
    // Sanity of the content: normals are unit (or 0 where nothing is covered), depth is finite
    // and positive where covered.
    size_t covered = 0;
    for (size_t i = 0; i < 64u * 48u; ++i) {
        float nx = b.channels["N.X"][i], ny = b.channels["N.Y"][i], nz = b.channels["N.Z"][i];
        float len = std::sqrt(nx * nx + ny * ny + nz * nz);
        if (len == 0.0f) continue;
        ++covered;
        EXPECT_NEAR(len, 1.0f, 1e-3f) << i;
        EXPECT_TRUE(std::isfinite(b.channels["Z"][i]) && b.channels["Z"][i] > 0.0f) << i;
    }
    EXPECT_GT(covered, 64u * 48u / 2) << "the Cornell box should fill most of the image";
    for (const char* png : {"Z", "P", "N", "albedo", "specular", "shininess", "id", "overdraw"})
        EXPECT_TRUE(fs::is_regular_file(out + "/" + png + ".png")) << png << ".png";
    for (const char* f : {"beauty.exr", "beauty.png", "stats.json"}) EXPECT_TRUE(fs::is_regular_file(out + "/" + f)) << f;
    EXPECT_TRUE(temporaries(out).empty());
}

TEST_F(Cli, BuffersListWritesOnlyThose) {
    std::string out = path("out");
    Result r = run(args({"render", "builtin:cornell", "--buffers", "N,Z", "--out", out}));
    ASSERT_EQ(r.status, 0) << r.output;
    obscura::ExrImage b = obscura::read_exr(out + "/buffers.exr");
    for (const char* c : {"Z", "N.X", "N.Y", "N.Z"}) EXPECT_TRUE(b.channels.count(c)) << c;
    // The overdraw count and the id are nothing shading needs: not asked for, not written.
    for (const char* c : {"overdraw", "id"}) EXPECT_FALSE(b.channels.count(c)) << c << " was not asked for";
    EXPECT_TRUE(fs::is_regular_file(out + "/N.png"));
    EXPECT_TRUE(fs::is_regular_file(out + "/Z.png"));
    EXPECT_FALSE(fs::exists(out + "/overdraw.png"));
    EXPECT_FALSE(fs::exists(out + "/id.png"));
    // An unknown buffer name is refused.
    Result bad = run(args({"render", "builtin:cornell", "--buffers=N,bogus", "--out", path("bad")}));
    EXPECT_EQ(bad.status, 1) << bad.output;
    EXPECT_TRUE(contains(bad.output, "obscura: error:")) << bad.output;
    EXPECT_TRUE(contains(bad.output, "bogus")) << bad.output;
}

TEST_F(Cli, BadFlagsAreUsageErrors) {
    const std::vector<std::vector<std::string>> cases = {
        {"render", "builtin:cornell", "--frobnicate"},
        {"render", "builtin:cornell", "--size", "64"},
        {"render", "builtin:cornell", "--size", "0x48"},
        {"render", "builtin:cornell", "--size", "-64x48"},
        {"render", "builtin:cornell", "--size", "64x48x2"},
        {"render", "builtin:cornell", "--size", "100000x100000"},
        {"render", "builtin:cornell", "--size", "16385x16"},
        {"render", "builtin:cornell", "--threads", "zero"},
        {"render", "builtin:cornell", "--threads", "0"},
        {"render", "builtin:cornell", "--ao-samples", "0"},
        {"render", "builtin:cornell", "--ao-radius", "nan"},
        {"render", "builtin:cornell", "--ambient", "-1"},
        {"render", "builtin:cornell", "--size"},
        {"render", "builtin:cornell", "builtin:plane"},
        {"render"},
        {"frobnicate", "builtin:cornell"},
        {},
        // Every subcommand reads its flags through core/args.h: --flag=value, and the same checks.
        {"render", "builtin:cornell", "--size=0x48"},
        {"study", "builtin:cornell", "--runs=0"},
        {"study", "builtin:cornell", "--size", "64"},
        {"profile", "builtin:cornell", "--runs=0"},
        {"profile", "builtin:cornell", "--size=64x"},
        {"profile", "builtin:cornell", "--frobnicate=1"},
        // A bad value of a choice flag is a bad command line too, whichever parser refuses it.
        {"render", "builtin:cornell", "--ao", "bogus"},
        {"plan", "builtin:cornell", "--ao=bogus"},
        {"render", "builtin:cornell", "--pipeline", "bogus"},
        {"render", "builtin:cornell", "--light-culling", "bogus"},
        {"study", "builtin:cornell", "--methods", "bogus"},
        // Each subcommand, for the settings they share and for its own.
        {"plan", "builtin:cornell", "--size", "16385x16"},
        {"study", "builtin:cornell", "--size", "16385x16"},
        {"profile", "builtin:cornell", "--size", "16385x16"},
        {"render", "builtin:cornell", "--ao-radius", "0"},
        {"plan", "builtin:cornell", "--ao-radius=0"},
        {"study", "builtin:cornell", "--ao-radius", "0"},
        {"study", "builtin:cornell", "--ao-radius", "-1"},
        {"render", "builtin:cornell", "--pixel", "1280,0"},
        {"plan"},
        {"study", "builtin:cornell", "builtin:plane"},
        {"study", "--frobnicate"},
        {"study", "--threads", "0"},
        {"study", "--timing", "mean"},
        {"study", "--samples", "4,x"},
        {"profile"},
        {"profile", "builtin:cornell", "--threads", "0"},
        {"profile", "builtin:cornell", "--lights", "1,x"},
        {"profile", "builtin:cornell", "--layers", "1,2"},
        {"profile", "builtin:cornell", "--order", "sideways"},
        {"profile", "builtin:cornell", "--metric", "gpu"},
        {"profile", "builtin:cornell", "builtin:plane"},
    };
    std::vector<std::vector<std::string>> commands;
    for (const auto& c : cases) commands.push_back(args(c, {"--out", path("never")}));
    std::vector<Result> results = run_all(commands);
    for (size_t i = 0; i < cases.size(); ++i) {
        std::string line;
        for (const std::string& a : cases[i]) line += a + " ";
        SCOPED_TRACE(line);
        EXPECT_EQ(results[i].status, 1) << results[i].output;
        EXPECT_TRUE(contains(results[i].output, "obscura: error:")) << results[i].output;
        EXPECT_EQ(results[i].output.find("obscura: error:"), results[i].output.rfind("obscura: error:")) << "one error, once";
    }
    EXPECT_FALSE(fs::exists(path("never"))) << "a usage error must not create the output folder";
    // The size limit is stated.
    EXPECT_TRUE(contains(results[5].output, "16384")) << results[5].output;
    EXPECT_TRUE(contains(results[0].output, "--frobnicate")) << results[0].output;
}

TEST_F(Cli, MissingSceneFile) {
    std::string missing = path("no_such_scene.gltf");
    std::vector<Result> r = run_all({args({"render", missing, "--out", path("out")}),
                                     args({"render", path("no_such.obj"), "--out", path("out")}),
                                     {"plan", missing},
                                     args({"render", "builtin:no_such_builtin", "--out", path("out")})});
    EXPECT_EQ(r[0].status, 2) << r[0].output;
    EXPECT_TRUE(contains(r[0].output, "obscura: error:")) << r[0].output;
    EXPECT_TRUE(contains(r[0].output, missing)) << r[0].output;
    EXPECT_EQ(r[1].status, 2) << r[1].output;
    EXPECT_TRUE(contains(r[1].output, path("no_such.obj"))) << r[1].output;
    EXPECT_EQ(r[2].status, 2) << r[2].output;
    EXPECT_TRUE(contains(r[2].output, missing)) << r[2].output;
    EXPECT_EQ(r[3].status, 2) << r[3].output;
    EXPECT_TRUE(contains(r[3].output, "obscura: error:")) << r[3].output;
    EXPECT_TRUE(contains(r[3].output, "no_such_builtin")) << r[3].output;
    EXPECT_FALSE(fs::exists(path("out/beauty.exr")));
}

// Bad input and bad output exit 2 from every subcommand, before any rendering.
TEST_F(Cli, BadInputExitsTwoFromEverySubcommand) {
    const std::string missing = path("no_such_scene.gltf");
    const std::string bad_extras = path("bad_extras.gltf");
    std::ofstream(bad_extras) << R"({"asset": {"version": "2.0"}, "scene": 0,
      "scenes": [{"nodes": [0], "extras": {"obscura": {"ao_radius": "big"}}}],
      "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]})";
    const std::vector<std::vector<std::string>> cases = {
        {"render", missing, "--out", path("out")},
        {"plan", missing},
        {"study", missing, "--out", path("out")},
        {"profile", missing, "--out", path("out")},
        {"render", "builtin:no_such_builtin", "--out", path("out")},
        {"study", "builtin:no_such_builtin", "--out", path("out")},
        {"profile", "builtin:no_such_builtin", "--out", path("out")},
        {"render", bad_extras, "--out", path("out")},
        {"plan", bad_extras},
        {"study", bad_extras, "--out", path("out")},
        {"render", "builtin:cornell", "--out", "/dev/full/x"},
        {"study", "builtin:cornell", "--out", "/dev/full/x"},
        {"profile", "builtin:cornell", "--out", "/dev/full/x"},
    };
    std::vector<std::vector<std::string>> commands;
    for (const auto& c : cases) commands.push_back(args(c));
    std::vector<Result> results = run_all(commands);
    for (size_t i = 0; i < cases.size(); ++i) {
        std::string line;
        for (const std::string& a : cases[i]) line += a + " ";
        SCOPED_TRACE(line);
        EXPECT_EQ(results[i].status, 2) << results[i].output;
        EXPECT_TRUE(contains(results[i].output, "obscura: error:")) << results[i].output;
    }
    for (size_t i : {0u, 2u, 3u}) EXPECT_TRUE(contains(results[i].output, missing)) << results[i].output;
    for (size_t i : {7u, 8u, 9u}) EXPECT_TRUE(contains(results[i].output, "extras.obscura.ao_radius")) << results[i].output;
    for (size_t i : {10u, 11u, 12u}) EXPECT_TRUE(contains(results[i].output, "/dev/full/x")) << results[i].output;
}

TEST_F(Cli, UnwritableOutput) {
    // Folders that cannot exist: below /dev/full and below a regular file (root can write
    // anywhere, so permissions would prove nothing); --out naming a regular file; plan --dot to
    // an impossible path.
    std::ofstream(path("plain_file")) << "x";
    const std::vector<std::string> bad_dirs = {"/dev/full/x", path("plain_file") + "/out", path("plain_file")};
    std::vector<std::vector<std::string>> commands;
    for (const std::string& out : bad_dirs) commands.push_back(args({"render", "builtin:cornell", "--out", out}));
    // The folder is fine but an output's name is taken by a folder, so the final rename fails
    // after the whole file was written: the error names the file and no temporary is left.
    const std::vector<std::string> taken = {"beauty.exr", "beauty.png", "stats.json", "buffers.exr"};
    for (const std::string& t : taken) {
        std::string out = path("taken_" + t);
        fs::create_directories(out + "/" + t + "/inside");
        commands.push_back(args({"render", "builtin:cornell", "--buffers", "--out", out}));
    }
    commands.push_back({"plan", "builtin:cornell", "--dot", "/dev/full/graph.dot"});
    std::vector<Result> r = run_all(commands);
    for (size_t i = 0; i < bad_dirs.size(); ++i) {
        SCOPED_TRACE(bad_dirs[i]);
        EXPECT_EQ(r[i].status, 2) << r[i].output;
        EXPECT_TRUE(contains(r[i].output, "obscura: error:")) << r[i].output;
        EXPECT_TRUE(contains(r[i].output, bad_dirs[i])) << r[i].output;
    }
    EXPECT_EQ(read_file(path("plain_file")), "x");
    for (size_t k = 0; k < taken.size(); ++k) {
        const Result& res = r[bad_dirs.size() + k];
        std::string out = path("taken_" + taken[k]);
        SCOPED_TRACE(taken[k]);
        EXPECT_EQ(res.status, 2) << res.output;
        EXPECT_TRUE(contains(res.output, "obscura: error:")) << res.output;
        EXPECT_TRUE(contains(res.output, out + "/" + taken[k])) << res.output;
        std::vector<std::string> tmp = temporaries(out);
        EXPECT_TRUE(tmp.empty()) << tmp.front();
        EXPECT_TRUE(fs::is_directory(out + "/" + taken[k] + "/inside")) << "the existing folder was disturbed";
        if (taken[k] != "stats.json") {
            EXPECT_FALSE(fs::exists(out + "/stats.json")) << "stats.json written after a failure";
        }
    }
    const Result& dot = r.back();
    EXPECT_EQ(dot.status, 2) << dot.output;
    EXPECT_TRUE(contains(dot.output, "/dev/full/graph.dot")) << dot.output;
}

TEST_F(Cli, Help) {
    std::vector<Result> r = run_all({{"--help"}, {"render", "--help"}, {"plan", "--help"}});
    const Result &main_help = r[0], &render_help = r[1], &plan_help = r[2];
    EXPECT_EQ(main_help.status, 0) << main_help.output;
    for (const char* s : {"render", "plan", "SCENE", "--help"}) EXPECT_TRUE(contains(main_help.output, s)) << s;
    EXPECT_EQ(render_help.status, 0) << render_help.output;
    for (const char* group : {"Image:", "Output:", "Ambient occlusion:", "Lighting:", "Frame graph:", "Execution:", "Buffers",
                              "Built-in scenes"})
        EXPECT_TRUE(contains(render_help.output, group)) << "render --help lacks the group " << group;
    for (const char* flag : {"--size", "--camera", "--out", "--buffers", "--check-finite", "--quiet", "--ao ", "--ao-samples",
                             "--ao-radius", "--ambient", "--no-default-light", "--no-cull", "--threads", "--dot"})
        EXPECT_TRUE(contains(render_help.output, flag)) << "render --help lacks " << flag;
    for (const std::string& c : kAllChannels) EXPECT_TRUE(contains(render_help.output, c)) << "render --help lacks channel " << c;
    for (const char* b : {"builtin:cornell", "builtin:spheres"}) EXPECT_TRUE(contains(render_help.output, b)) << b;
    EXPECT_EQ(plan_help.status, 0) << plan_help.output;
}

TEST_F(Cli, ThreadCountDoesNotChangeTheBuffers) {
    std::vector<obscura::ExrImage> images;
    std::vector<std::string> beauty;
    std::vector<Result> runs = run_all(
        {args({"render", "builtin:cornell", "--buffers", "--ao", "hbao", "--threads", "1", "--out", path("t1")}),
         args({"render", "builtin:cornell", "--buffers", "--ao", "hbao", "--threads", "2", "--out", path("t2")})});
    for (const char* threads : {"1", "2"}) {
        std::string out = path(std::string("t") + threads);
        const Result& r = runs[size_t(threads[0] - '1')];
        ASSERT_EQ(r.status, 0) << r.output;
        images.push_back(obscura::read_exr(out + "/buffers.exr"));
        json stats = json::parse(read_file(out + "/stats.json"));
        EXPECT_EQ(stats["threads"].get<int>(), std::atoi(threads));
        beauty.push_back(read_file(out + "/beauty.png"));
    }
    ASSERT_EQ(images[0].channels.size(), images[1].channels.size());
    ASSERT_GE(images[0].channels.size(), kAllChannels.size());
    for (const auto& [name, data] : images[0].channels) {
        ASSERT_TRUE(images[1].channels.count(name)) << name;
        const auto& other = images[1].channels.at(name);
        ASSERT_EQ(data.size(), other.size()) << name;
        EXPECT_EQ(std::memcmp(data.data(), other.data(), data.size() * sizeof(float)), 0) << "channel " << name << " differs";
    }
    EXPECT_EQ(beauty[0], beauty[1]) << "beauty.png differs between 1 and 2 threads";
}

TEST_F(Cli, Plan) {
    std::string out = path("out");
    std::vector<Result> r = run_all({{"plan", "builtin:cornell", "--size", "64x48"},
                                     args({"render", "builtin:cornell", "--out", out}),
                                     {"plan", "builtin:cornell", "--dot", path("g.dot")}});
    const Result& plan = r[0];
    ASSERT_EQ(plan.status, 0) << plan.output;
    EXPECT_TRUE(contains(plan.output, "builtin:cornell")) << plan.output;
    // The Cornell box is a 2-unit cube: the default radius is the fraction of its half diagonal sqrt(3).
    char ao_line[160];
    std::snprintf(ao_line, sizeof ao_line, "AO: none, 16 samples, radius %g (default (%g%% of the bounding-sphere radius %.4g))",
                  double(float(obscura::kDefaultAoRadiusFraction * std::sqrt(3.0))), 100.0 * obscura::kDefaultAoRadiusFraction, std::sqrt(3.0));
    EXPECT_TRUE(contains(plan.output, ao_line)) << "the defaults, and where the radius came from: " << ao_line << " in " << plan.output;
    // It prints the passes the render runs (names from a real render's stats.json).
    ASSERT_EQ(r[1].status, 0) << r[1].output;
    json stats = json::parse(read_file(out + "/stats.json"));
    ASSERT_FALSE(stats["passes"].empty());
    for (const json& p : stats["passes"]) EXPECT_TRUE(contains(plan.output, p["name"].get<std::string>())) << p["name"];
    ASSERT_EQ(r[2].status, 0) << r[2].output;
    EXPECT_TRUE(contains(read_file(path("g.dot")), "digraph"));
}

// --ao-guard-band is for the screen-space methods (is_screen_space): with hybrid, as with raytraced,
// the render succeeds without a band, and its AO line (stderr and `plan`) and stats.json say so;
// with gtao the band is drawn (the contrast, so the checks can fail).
TEST_F(Cli, GuardBandIsIgnoredByHybridAndSaidSo) {
    const std::string hybrid = path("hybrid"), gtao = path("gtao");
    const std::vector<std::string> band = {"--ao-guard-band", "16", "--ao-samples", "4", "--size", "64x48"};
    std::vector<Result> r = run_all({args({"plan", "builtin:cornell", "--ao", "hybrid", "--ao-hybrid-rays", "4"}, band),
                                     args({"render", "builtin:cornell", "--ao", "hybrid", "--ao-hybrid-rays", "4", "--out", hybrid}, band),
                                     args({"render", "builtin:cornell", "--ao", "gtao", "--out", gtao}, band)});
    const std::string ignored = "guard band ignored (hybrid traces rays at every pixel whose gtao taps leave the screen)";
    for (const Result& x : r) ASSERT_EQ(x.status, 0) << x.output;
    EXPECT_TRUE(contains(r[0].output, "AO: hybrid, 4 samples")) << r[0].output;
    EXPECT_TRUE(contains(r[0].output, ignored)) << r[0].output;
    const std::string graph = r[0].output.substr(0, r[0].output.find("\nRules:"));  // the rules name the pass too
    EXPECT_FALSE(contains(graph, "rasterize.band")) << r[0].output;
    EXPECT_TRUE(contains(r[1].output, ignored)) << r[1].output;
    EXPECT_FALSE(contains(r[2].output, "guard band ignored")) << r[2].output;
    EXPECT_TRUE(contains(r[2].output, "guard band 16 px (used: 16 px)")) << r[2].output;
    auto passes = [&](const std::string& out) {
        const json stats = json::parse(read_file(out + "/stats.json"));
        std::set<std::string> names;
        for (const json& p : stats["passes"]) names.insert(p["name"].get<std::string>());
        return names;
    };
    EXPECT_EQ(json::parse(read_file(hybrid + "/stats.json"))["ao"]["guard_band"], 0);
    EXPECT_EQ(passes(hybrid).count("rasterize.band"), 0u);
    EXPECT_EQ(json::parse(read_file(gtao + "/stats.json"))["ao"]["guard_band"], 16);
    EXPECT_EQ(passes(gtao).count("rasterize.band"), 1u);
}

TEST_F(Cli, InterruptLeavesNoPartialFiles) {
    std::string out = path("out");
    std::string log = path("interrupt.txt");
    pid_t pid = start({"render", "builtin:spheres?n=40&seg=64", "--size", "1920x1080", "--ao", "raytraced", "--ao-samples", "1024",
                       "--buffers", "--out", out},
                      log);
    ASSERT_GT(pid, 0);
    // Wait until it is rendering (it says so on stderr; starting can take a while on a busy
    // machine), then a little longer, then interrupt.
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    int st = 0;
    bool finished = false;
    while (!contains(read_file(log), "rendering") && std::chrono::steady_clock::now() < deadline) {
        if (waitpid(pid, &st, WNOHANG) == pid) { finished = true; break; }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!finished) {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        finished = waitpid(pid, &st, WNOHANG) == pid;
    }
    // 1024 rays a pixel at 1080p take minutes on any machine: finishing first means it failed.
    ASSERT_FALSE(finished) << "the render ended before it could be interrupted: " << read_file(log);
    ASSERT_TRUE(contains(read_file(log), "rendering")) << "never started rendering: " << read_file(log);
    ASSERT_EQ(kill(pid, SIGINT), 0);
    int status = wait_for(pid);
    std::string output = read_file(log);
    EXPECT_EQ(status, 128 + SIGINT) << output;
    EXPECT_TRUE(contains(output, "interrupted")) << output;
    std::vector<std::string> tmp = temporaries(out);
    EXPECT_TRUE(tmp.empty()) << tmp.front();
    // Interrupted while rendering, before any output: nothing at all is left, not even a
    // partial beauty file. (Whatever exists would have to be whole: writes are atomic.)
    for (const char* f : {"beauty.exr", "beauty.png", "buffers.exr", "stats.json"})
        EXPECT_FALSE(fs::exists(out + "/" + f)) << f << " exists after an interrupted render";
}

// A scene asks for effects through glTF extras on the scene; flags given on the command line win.
TEST_F(Cli, SceneExtrasAskForEffectsAndFlagsOverride) {
    std::string gltf = path("extras.gltf");
    std::ofstream(gltf) << R"({"asset": {"version": "2.0"}, "scene": 0,
      "scenes": [{"nodes": [0], "extras": {"obscura": {"ao": "gtao", "ao_radius": 0.25, "ao_samples": 8, "ambient": 0.3}}}],
      "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]})";
    std::string asked = path("asked"), overridden = path("overridden");
    std::vector<Result> r = run_all({args({"render", gltf, "--out", asked}),
                                     args({"render", gltf, "--out", overridden, "--ao", "none", "--ao-radius", "0.5"})});
    ASSERT_EQ(r[0].status, 0) << r[0].output;
    ASSERT_EQ(r[1].status, 0) << r[1].output;
    auto ran = [](const json& stats, const std::string& pass) {
        for (const json& p : stats["passes"])
            if (p["name"] == pass) return true;
        return false;
    };
    json a = json::parse(read_file(asked + "/stats.json")), b = json::parse(read_file(overridden + "/stats.json"));
    EXPECT_TRUE(ran(a, "ao.gtao")) << a.dump(1);
    EXPECT_EQ(a["ao"]["method"], "gtao");
    EXPECT_FLOAT_EQ(a["ao"]["radius"].get<float>(), 0.25f);
    EXPECT_EQ(a["ao"]["samples"], 8);
    EXPECT_FALSE(ran(b, "ao.gtao")) << b.dump(1);
    EXPECT_EQ(b["ao"]["method"], "none");
    EXPECT_FLOAT_EQ(b["ao"]["radius"].get<float>(), 0.5f);
    EXPECT_EQ(b["ao"]["samples"], 8) << "a value the flags do not give still comes from the scene";
}

// A scene in millimetres under an AO radius of 0.5 (a metre scene's) renders (exit 0) with a
// warning on stderr naming the scene, the method and the radius; --ao-radius at the scale of the
// scene silences it, and so does the default, a fraction of the scene's size; stats.json says
// where the radius came from.
TEST_F(Cli, AoRadiusUnderAPixelIsWarnedAbout) {
    // A 4 m floor with a 1 m box on it, in millimetres: the bounding sphere's radius R is
    // |(4000, 1000, 4000)| / 2 = 2872 mm. The camera framing it (no camera in an OBJ) sits 1.1 R /
    // sin(22.5 deg) = 8256 mm from its centre, so at 160x120 a covered point at depth z in
    // [D - R, D + R] sees 120 / (2 tan(22.5 deg) z) pixels per mm: at most 0.027 (0.5 mm is 0.013
    // pixel), at least 0.013 (500 mm is 6.5 pixels; the default's 5% of R, 144 mm, is 1.9).
    const std::string obj = path("box_mm.obj");
    std::ofstream(obj) << "v -2000 0 -2000\nv 2000 0 -2000\nv 2000 0 2000\nv -2000 0 2000\n"
                          "v -500 0 -500\nv 500 0 -500\nv 500 0 500\nv -500 0 500\n"
                          "v -500 1000 -500\nv 500 1000 -500\nv 500 1000 500\nv -500 1000 500\n"
                          "f 1 4 3 2\nf 8 7 11 12\nf 7 6 10 11\nf 6 5 9 10\nf 5 8 12 9\nf 12 11 10 9\n";
    const std::string metre = path("metre"), flag = path("flag"), dflt = path("default");
    const std::vector<std::string> small = {"--size", "160x120", "--quiet", "--ao", "gtao"};
    std::vector<Result> r = run_all({args({"render", obj, "--out", metre, "--ao-radius", "0.5"}, small),
                                     args({"render", obj, "--out", flag, "--ao-radius", "500"}, small),
                                     args({"render", obj, "--out", dflt}, small)});
    for (const Result& x : r) ASSERT_EQ(x.status, 0) << x.output;
    EXPECT_TRUE(contains(r[0].output, "obscura: warning: " + obj + ": --ao gtao, AO radius 0.5 (flag): the radius projects "
                                      "to under one pixel at ")) << r[0].output;
    EXPECT_TRUE(contains(r[0].output, "pass --ao-radius ")) << r[0].output;
    json a = json::parse(read_file(metre + "/stats.json")), b = json::parse(read_file(flag + "/stats.json")),
         c = json::parse(read_file(dflt + "/stats.json"));
    EXPECT_EQ(a["ao_radius_source"], "flag");
    EXPECT_FLOAT_EQ(a["ao_radius"].get<float>(), 0.5f);
    ASSERT_FALSE(a["warnings"].empty());
    EXPECT_TRUE(contains(r[0].output, a["warnings"][0].get<std::string>())) << "stats.json holds what stderr said";
    EXPECT_FALSE(contains(r[1].output, "warning:")) << r[1].output;
    EXPECT_EQ(b["ao_radius_source"], "flag");
    EXPECT_FLOAT_EQ(b["ao_radius"].get<float>(), 500.0f);
    EXPECT_TRUE(b["warnings"].empty()) << b["warnings"].dump();
    // The default: the fraction of R = |(4000, 1000, 4000)| / 2, and no warning.
    const double R = 0.5 * std::sqrt(4000.0 * 4000.0 * 2 + 1000.0 * 1000.0);
    EXPECT_FLOAT_EQ(c["ao_radius"].get<float>(), float(obscura::kDefaultAoRadiusFraction * R));
    char source[128];
    std::snprintf(source, sizeof source, "default (%g%% of the bounding-sphere radius %.4g)", 100.0 * obscura::kDefaultAoRadiusFraction, R);
    EXPECT_EQ(c["ao_radius_source"], source);
    EXPECT_FALSE(contains(r[2].output, "warning:")) << r[2].output;
    EXPECT_TRUE(c["warnings"].empty()) << c["warnings"].dump();
}

// A frame whose buffers would not fit in memory is refused before anything is allocated, with the
// bytes it needs; OBSCURA_MEMORY_LIMIT stands in for the machine's available memory.
TEST_F(Cli, SizeThatDoesNotFitInMemoryIsRefusedUpFront) {
    std::string out = path("out");
    setenv("OBSCURA_MEMORY_LIMIT", "20000000", 1);  // 20 MB
    std::vector<Result> r = run_all({{"render", "builtin:cornell", "--size", "2000x2000", "--quiet", "--out", out},
                                     {"render", "builtin:cornell", "--size", "64x48", "--quiet", "--out", path("small")},
                                     {"render", "builtin:cornell", "--size", "400x300", "--ssaa", "8", "--quiet", "--out", path("ss")}});
    unsetenv("OBSCURA_MEMORY_LIMIT");
    EXPECT_EQ(r[0].status, 2) << r[0].output;
    EXPECT_TRUE(contains(r[0].output, "needs")) << r[0].output;
    EXPECT_TRUE(contains(r[0].output, "bytes")) << r[0].output;
    EXPECT_FALSE(fs::exists(out + "/beauty.exr"));
    EXPECT_EQ(r[1].status, 0) << r[1].output;  // a frame that fits still renders under the same limit
    EXPECT_EQ(r[2].status, 2) << r[2].output;  // 3200x2400 supersampled does not fit either
    EXPECT_TRUE(contains(r[2].output, "needs")) << r[2].output;
}

// --threads N is what the study's and the profile's reports state (a process-wide limit, which a
// task arena's own concurrency does not show).
TEST_F(Cli, StudyAndProfileReportTheirThreadLimit) {
    std::vector<Result> r = run_all(
        {{"study", "builtin:cornell", "--methods", "gtao", "--samples", "4", "--reference-samples", "4", "--runs", "1",
          "--size", "16x12", "--threads", "1", "--quiet", "--out", path("study")},
         {"profile", "builtin:cornell", "--lights", "1", "--runs", "1", "--size", "16x12", "--threads", "1", "--quiet", "--out",
          path("profile")}});
    ASSERT_EQ(r[0].status, 0) << r[0].output;
    ASSERT_EQ(r[1].status, 0) << r[1].output;
    EXPECT_EQ(json::parse(read_file(path("study/study.json")))["threads"], 1);
    EXPECT_EQ(json::parse(read_file(path("profile/profile.json")))["threads"], 1);
}

// --ao-radius has one rule for every subcommand: a positive finite length. 0 is refused (an
// integral over no distance is --ao none, and the ray-traced reference would have no ray to trace).
TEST(CliSettings, AoRadiusHasOneRule) {
    using obscura::UsageError;
    for (const char* v : {"0", "-0", "-0.5", "nan", "inf", "1e39", "x", ""}) {
        SCOPED_TRACE(v);
        EXPECT_THROW(obscura::parse_render_command("render", {"builtin:cornell", "--ao-radius", v}), UsageError);
        EXPECT_THROW(obscura::parse_render_command("plan", {"builtin:cornell", std::string("--ao-radius=") + v}), UsageError);
        EXPECT_THROW(obscura::parse_study_command({"--ao-radius", v}), UsageError);
    }
    for (const char* v : {"0.25", "1e-3", "40"}) {
        SCOPED_TRACE(v);
        const float r = std::strtof(v, nullptr);
        EXPECT_EQ(obscura::parse_render_command("render", {"builtin:cornell", "--ao-radius", v}).effects.ao_radius, r);
        EXPECT_EQ(obscura::parse_study_command({"--ao-radius", v}).settings.radius, r);
    }
    // The scene's extras take the same rule, as bad input (Error, exit 2) rather than a bad flag.
    obscura::Scene scene = obscura::load_scene("builtin:cornell");
    scene.extras_json = R"({"obscura": {"ao_radius": 0}})";
    try {
        obscura::resolve_scene_effects(scene, {});
        ADD_FAILURE() << "a radius of 0 in the extras was accepted";
    } catch (const UsageError&) {
        ADD_FAILURE() << "the scene's extras are input, not the command line";
    } catch (const obscura::Error& e) {
        EXPECT_TRUE(contains(e.what(), "builtin:cornell")) << e.what();
    }
}

// The image-size limit is the documented 16384 per side for every subcommand.
TEST(CliSettings, MaxImageSideIsTheSameForEverySubcommand) {
    using obscura::UsageError;
    EXPECT_EQ(obscura::parse_render_command("render", {"s", "--size", "16384x1"}).frame.width, 16384);
    EXPECT_EQ(obscura::parse_study_command({"--size", "16384x1"}).settings.width, 16384);
    EXPECT_EQ(obscura::parse_profile_command({"s", "--size", "16384x1"}).settings.width, 16384);
    EXPECT_THROW(obscura::parse_render_command("plan", {"s", "--size", "1x16385"}), UsageError);
    EXPECT_THROW(obscura::parse_study_command({"--size", "1x16385"}), UsageError);
    EXPECT_THROW(obscura::parse_profile_command({"s", "--size", "1x16385"}), UsageError);
    // One limit (frame.h), and every help text states it.
    EXPECT_EQ(obscura::kMaxImageSide, 16384);
    const std::string side = "at most " + std::to_string(obscura::kMaxImageSide) + " per side";
    EXPECT_NE(obscura::render_help().find(side), std::string::npos) << obscura::render_help();
    EXPECT_NE(obscura::study_help().find(side), std::string::npos) << obscura::study_help();
    EXPECT_NE(obscura::profile_help().find(side), std::string::npos) << obscura::profile_help();
}

// A list of counts is a set of sweep points for every subcommand: increasing, each once.
TEST(CliSettings, CountListsAreSortedAndDeduplicated) {
    EXPECT_EQ(obscura::parse_profile_command({"s", "--lights", "16,1,4,1"}).settings.lights, (std::vector<int>{1, 4, 16}));
    EXPECT_EQ(obscura::parse_profile_command({"builtin:spheres", "--layers=4,1,4"}).settings.layers, (std::vector<int>{1, 4}));
    EXPECT_EQ(obscura::parse_study_command({"--samples", "16,1,4,1"}).settings.samples, (std::vector<int>{1, 4, 16}));
    EXPECT_THROW(obscura::parse_profile_command({"s", "--lights", ""}), obscura::UsageError);
    EXPECT_THROW(obscura::parse_study_command({"--samples", ","}), obscura::UsageError);
}

// The common flags read the same way everywhere: --flag=value, -q, --threads' range, one scene.
TEST(CliSettings, CommonFlagsReadTheSameEverywhere) {
    const obscura::RenderCommand r = obscura::parse_render_command("render", {"--threads=3", "-q", "--out=o", "s"});
    const obscura::StudyCommand st = obscura::parse_study_command({"--threads=3", "-q", "--out=o", "s"});
    const obscura::ProfileCommand p = obscura::parse_profile_command({"--threads=3", "-q", "--out=o", "s"});
    EXPECT_EQ(r.common.threads, 3);
    EXPECT_EQ(st.threads, 3);
    EXPECT_EQ(p.threads, 3);
    EXPECT_TRUE(r.common.quiet);
    EXPECT_FALSE(st.settings.progress);
    EXPECT_FALSE(p.settings.progress);
    EXPECT_EQ(r.common.out, "o");
    EXPECT_EQ(st.settings.out, "o");
    EXPECT_EQ(p.settings.out, "o");
    EXPECT_EQ(r.common.scene, "s");
    EXPECT_EQ(st.scene, "s");
    EXPECT_EQ(p.settings.scene, "s");
    for (const char* flag : {"--threads=1025", "--size=0x1"}) {
        EXPECT_THROW(obscura::parse_render_command("render", {"s", flag}), obscura::UsageError) << flag;
        EXPECT_THROW(obscura::parse_study_command({"s", flag}), obscura::UsageError) << flag;
        EXPECT_THROW(obscura::parse_profile_command({"s", flag}), obscura::UsageError) << flag;
    }
}

// The scene's extras under the caller's overrides, one resolution for every caller.
TEST(CliSettings, SceneEffectsOverridesThenExtrasThenDefaults) {
    obscura::Scene scene = obscura::load_scene("builtin:cornell");
    const obscura::AoSettings defaults;
    obscura::SceneEffects e = obscura::resolve_scene_effects(scene, {});
    EXPECT_EQ(e.ao, defaults.method);
    EXPECT_EQ(e.ao_samples, defaults.samples);
    EXPECT_EQ(e.ao_radius, float(obscura::kDefaultAoRadiusFraction * std::sqrt(3.0))) << "the fraction of the 2-unit cube's half diagonal";
    EXPECT_FALSE(e.ambient.has_value());
    scene.extras_json = R"({"obscura": {"ao": "gtao", "ao_radius": 0.25, "ao_samples": 1024, "ambient": 0.3}, "other": 1})";
    e = obscura::resolve_scene_effects(scene, {});
    EXPECT_EQ(e.ao, obscura::AoMethod::Gtao);
    EXPECT_EQ(e.ao_radius, 0.25f);
    EXPECT_EQ(e.ao_samples, 1024);
    ASSERT_TRUE(e.ambient.has_value());
    EXPECT_EQ(e.ambient->x, 0.3f);
    obscura::EffectOverrides o;
    o.ao = obscura::AoMethod::None;
    o.ao_radius = 2.0f;
    e = obscura::resolve_scene_effects(scene, o);
    EXPECT_EQ(e.ao, obscura::AoMethod::None);
    EXPECT_EQ(e.ao_radius, 2.0f);
    EXPECT_EQ(e.ao_samples, 1024) << "what the overrides leave unset still comes from the extras";
    obscura::FrameSettings fs;
    e.apply_to(fs);
    EXPECT_EQ(fs.ao.method, obscura::AoMethod::None);
    EXPECT_EQ(fs.ao.radius, 2.0f);
    EXPECT_EQ(fs.ao.samples, 1024);
    // Extras that are not JSON, or say nothing to obscura, ask for nothing; malformed ones are errors.
    for (const char* quiet : {"not json", "[1]", R"({"other": {"ao": 3}})"}) {
        scene.extras_json = quiet;
        EXPECT_EQ(obscura::resolve_scene_effects(scene, {}).ao, defaults.method) << quiet;
    }
    for (const char* bad : {R"({"obscura": []})", R"({"obscura": {"ao": "bogus"}})", R"({"obscura": {"ao": 1}})",
                            R"({"obscura": {"ao_samples": 2.5}})", R"({"obscura": {"ao_samples": 100000}})",
                            R"({"obscura": {"ao_samples": 0}})", R"({"obscura": {"ao_radius": "big"}})",
                            R"({"obscura": {"ambient": -1}})", R"({"obscura": {"ambient": null}})"}) {
        scene.extras_json = bad;
        EXPECT_THROW(obscura::resolve_scene_effects(scene, {}), obscura::Error) << bad;
    }
}
