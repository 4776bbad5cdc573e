// The pipeline flags of the command line end to end, as a separate process: --pipeline, --light-culling,
// --lights, --ssaa, --pixel and `obscura profile`, with their errors. Tiny images only.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {
const std::string kObscura = OBSCURA_BINARY_DIR "/bin/obscura";

struct Result { int status; std::string out, err; };
Result run(const std::string& args) {
    fs::path dir = fs::temp_directory_path() / ("obscura_pcli_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::string o = (dir / "stdout").string(), e = (dir / "stderr").string();
    int rc = std::system((kObscura + " " + args + " >" + o + " 2>" + e).c_str());
    auto slurp = [](const std::string& p) {
        std::ifstream f(p);
        std::stringstream ss;
        ss << f.rdbuf();
        return ss.str();
    };
    return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(o), slurp(e)};
}
std::string tmp(const std::string& name) {
    fs::path p = fs::temp_directory_path() / ("obscura_pcli_" + std::to_string(::getpid())) / name;
    fs::remove_all(p);
    return p.string();
}
}  // namespace

TEST(PipelinesCli, BadValuesExitOneNamingTheFlag) {
    for (const char* args : {"--pipeline bogus", "--light-culling bogus", "--ssaa 0", "--lights -3", "--pixel 3"}) {
        Result r = run(std::string("render builtin:cornell --size 32x24 --quiet --out ") + tmp("bad") + " " + args);
        EXPECT_EQ(r.status, 1) << args << ": " << r.err;
        std::string flag = std::string(args).substr(0, std::string(args).find(' '));
        EXPECT_NE(r.err.find(flag), std::string::npos) << args << ": " << r.err;
    }
    Result r = run("render builtin:cornell --size 32x24 --quiet --pixel 32,0 --out " + tmp("bad"));
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find("--pixel"), std::string::npos) << r.err;
    r = run("render builtin:cornell --size 32x24 --quiet --pipeline forward --ao gtao --out " + tmp("bad"));
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("forward-zprepass"), std::string::npos) << r.err;
}

TEST(PipelinesCli, StatsNameThePipelineAndCountShading) {
    std::string out = tmp("stats");
    Result r = run("render builtin:cornell --size 40x30 --quiet --pipeline forward --lights 8 --light-culling clustered --ssaa 2 --out " + out);
    ASSERT_EQ(r.status, 0) << r.err;
    std::ifstream f(out + "/stats.json");
    nlohmann::json j = nlohmann::json::parse(f);
    EXPECT_EQ(j["pipeline"], "forward");
    EXPECT_EQ(j["light_culling"], "clustered");
    EXPECT_EQ(j["render_width"], 80);
    bool forward = false;
    for (const auto& p : j["passes"])
        if (p["name"] == "forward") {
            forward = true;
            EXPECT_GT(p["fragments_shaded"].get<uint64_t>(), 0u);
            EXPECT_GT(p["light_evaluations"].get<uint64_t>(), 0u);
            EXPECT_GT(p["bytes_written"].get<uint64_t>(), 0u);
        }
    EXPECT_TRUE(forward);
}

TEST(PipelinesCli, PixelPrintsEachPass) {
    Result r = run("render builtin:cornell --size 40x30 --quiet --lights 4 --light-culling tiled --pixel 20,15 --out " + tmp("pixel"));
    ASSERT_EQ(r.status, 0) << r.err;
    for (const char* s : {"[rasterize]", "[gbuffer]", "[light_culling.tiled]", "[shade]", "[beauty]", "depth test passed"})
        EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
}

TEST(PipelinesCli, ProfileWritesCsvJsonSvgHtml) {
    std::string out = tmp("profile");
    Result r = run("profile 'builtin:spheres?n=2&seg=8' --size 48x27 --lights 1,8 --layers 1,2 --runs 1 --quiet --out " + out);
    ASSERT_EQ(r.status, 0) << r.err;
    std::ifstream csv(out + "/profile.csv");
    int lines = 0;
    for (std::string line; std::getline(csv, line);) ++lines;
    EXPECT_EQ(lines, 1 + 2 * 2 * 9);  // header + layers x lights x (3 pipelines x 3 culling modes)
    std::ifstream svg(out + "/profile.svg");
    std::stringstream ss;
    ss << svg.rdbuf();
    EXPECT_NE(ss.str().find("<svg"), std::string::npos);
    EXPECT_NE(ss.str().find("polyline"), std::string::npos);
    std::ifstream html(out + "/profile.html");
    std::stringstream hs;
    hs << html.rdbuf();
    EXPECT_NE(hs.str().find("<svg"), std::string::npos);  // the plot is inline: no network, no second file
    EXPECT_EQ(hs.str().find("http://"), hs.str().find("http://www.w3.org"));  // no external references
    std::ifstream jf(out + "/profile.json");
    nlohmann::json j = nlohmann::json::parse(jf);
    EXPECT_EQ(j["configurations"].size(), 36u);
    r = run("profile builtin:cornell --layers 1,2 --out " + out);
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find("--layers"), std::string::npos) << r.err;
}
