// The inspector page (--inspect): its encoding round-trips exactly and downsamples to its budget;
// and, in headless Chromium driven over the DevTools protocol, the page lists every channel of
// buffers.exr, hovering a pixel shows the EXR's exact values, the difference view and the pass
// panel agree with the files, and a screenshot is saved. Chromium is Debian's `chromium`
// (OBSCURA_CHROMIUM overrides the path); where it is absent the browser tests skip, saying so.
//
// The protocol runs over --remote-debugging-pipe: JSON messages ending in a NUL byte, commands
// written to the browser's fd 3, replies and events read from its fd 4. No socket, no port.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include <OpenImageIO/imageio.h>

#include "core/encoding.h"
#include "core/error.h"
#include "core/image_io.h"
#include "frame/frame.h"
#include "inspect/inspector.h"
#include "scene/scene.h"
#include "test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
const std::string kObscura = OBSCURA_BINARY_DIR "/bin/obscura";

std::string find_chromium() {
    if (const char* env = std::getenv("OBSCURA_CHROMIUM")) return access(env, X_OK) == 0 ? env : "";
    for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"})
        if (access(p, X_OK) == 0) return p;
    return "";
}

std::string read_file(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

json page_data(const std::string& html) {
    const std::string open = "<script type=\"application/json\" id=\"obscura-data\">";
    size_t a = html.find(open), b = html.find("</script>", a);
    if (a == std::string::npos || b == std::string::npos) throw obscura::Error("no data in the page");
    a += open.size();
    return json::parse(html.substr(a, b - a));
}

// Bit-exact equality of a page's value text and a float from the EXR (NaN equals NaN).
::testing::AssertionResult same_value(const std::string& channel, const std::string& text, float expected) {
    char* end = nullptr;
    float shown = std::strtof(text.c_str(), &end);
    if (text.empty() || *end != '\0') return ::testing::AssertionFailure() << channel << ": page shows '" << text << "', not a number";
    if (std::isnan(shown) && std::isnan(expected)) return ::testing::AssertionSuccess();
    if (std::memcmp(&shown, &expected, 4) == 0) return ::testing::AssertionSuccess();
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", expected);
    return ::testing::AssertionFailure() << channel << ": page shows " << text << ", the EXR holds " << buf;
}

// A headless Chromium and one page of it, spoken to over the DevTools protocol on a pipe.
class Browser {
public:
    Browser(const std::string& binary, const std::string& profile, const std::string& log) {
        std::vector<std::string> args = {binary, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                                         "--disable-quic", "--no-first-run", "--disable-component-update", "--disable-sync",
                                         "--disable-extensions", "--disable-dev-shm-usage", "--hide-scrollbars", "--mute-audio", "--force-device-scale-factor=1",
                                         "--remote-debugging-pipe", "--user-data-dir=" + profile, "--window-size=1400,1000",
                                         "about:blank"};
        std::vector<char*> argv;
        for (std::string& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        int to_browser[2], from_browser[2];
        int logfd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (pipe(to_browser) != 0 || pipe(from_browser) != 0) throw obscura::Error("pipe failed");
        pid_ = fork();
        if (pid_ < 0) throw obscura::Error("fork failed");
        if (pid_ == 0) {
            // Child (only async-signal-safe calls): fd 3 = commands in, fd 4 = replies out, stdout/stderr to the log.
            int in = fcntl(to_browser[0], F_DUPFD, 10), out = fcntl(from_browser[1], F_DUPFD, 10), lg = logfd >= 0 ? fcntl(logfd, F_DUPFD, 10) : -1;
            dup2(in, 3);
            dup2(out, 4);
            if (lg >= 0) dup2(lg, 1), dup2(lg, 2);
            for (int fd = 5; fd < 1024; ++fd) close(fd);
            execv(binary.c_str(), argv.data());
            _exit(127);
        }
        if (logfd >= 0) close(logfd);
        close(to_browser[0]);
        close(from_browser[1]);
        to_ = to_browser[1];
        from_ = from_browser[0];
        signal(SIGPIPE, SIG_IGN);
        // Attach to the page target (flattened sessions: commands carry a sessionId).
        json targets = call("Target.getTargets", {});
        for (const json& t : targets["targetInfos"])
            if (t["type"] == "page") {
                session_ = call("Target.attachToTarget", {{"targetId", t["targetId"]}, {"flatten", true}})["sessionId"];
                break;
            }
        if (session_.empty()) session_ = call("Target.attachToTarget", {{"targetId", call("Target.createTarget", {{"url", "about:blank"}})["targetId"]}, {"flatten", true}})["sessionId"];
        page("Page.enable", {});
        page("Runtime.enable", {});
    }
    ~Browser() {
        try {
            call("Browser.close", {}, "", 5);
        } catch (...) {
        }
        close(to_);
        close(from_);
        for (int i = 0; i < 50; ++i) {
            if (waitpid(pid_, nullptr, WNOHANG) == pid_) return;
            usleep(100000);
        }
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
    }

    // A browser-level command; throws on a protocol error or after `seconds`.
    json call(const std::string& method, const json& params, const std::string& session = "", double seconds = 30) {
        int id = next_id_++;
        json msg = {{"id", id}, {"method", method}, {"params", params}};
        if (!session.empty()) msg["sessionId"] = session;
        std::string text = msg.dump();
        text.push_back('\0');
        for (size_t off = 0; off < text.size();) {
            ssize_t n = write(to_, text.data() + off, text.size() - off);
            if (n <= 0) throw obscura::Error("the browser closed its pipe (" + method + ")");
            off += size_t(n);
        }
        auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
        for (;;) {
            size_t nul;
            while ((nul = buffer_.find('\0')) != std::string::npos) {
                json reply = json::parse(buffer_.substr(0, nul));
                buffer_.erase(0, nul + 1);
                if (reply.value("id", -1) != id) continue;  // an event, or a reply to someone else
                if (reply.contains("error")) throw obscura::Error(method + ": " + reply["error"].dump());
                return reply["result"];
            }
            int left = int(std::chrono::duration<double, std::milli>(deadline - std::chrono::steady_clock::now()).count());
            if (left <= 0) throw obscura::Error("no reply to " + method + " in " + std::to_string(seconds) + " s");
            pollfd p{from_, POLLIN, 0};
            if (poll(&p, 1, left) <= 0) continue;
            char chunk[65536];
            ssize_t n = read(from_, chunk, sizeof chunk);
            if (n <= 0) throw obscura::Error("the browser exited (" + method + ")");
            buffer_.append(chunk, size_t(n));
        }
    }
    json page(const std::string& method, const json& params, double seconds = 30) { return call(method, params, session_, seconds); }

    // Evaluates a JavaScript expression in the page (awaiting a promise) and returns its value.
    json eval(const std::string& expression) {
        json r = page("Runtime.evaluate", {{"expression", expression}, {"awaitPromise", true}, {"returnByValue", true}});
        if (r.contains("exceptionDetails")) throw obscura::Error("page script failed: " + r["exceptionDetails"].dump());
        return r["result"].value("value", json());
    }
    // Opens a URL and waits until the page has decoded its data (body[data-ready]).
    void open(const std::string& url) {
        page("Page.navigate", {{"url", url}});
        for (int i = 0; i < 300; ++i) {
            json ready = eval("document.readyState === 'complete' && document.body ? (document.body.dataset.ready || '') : ''");
            if (ready == "1") return;
            if (ready == "error") throw obscura::Error("the page failed: " + eval("document.getElementById('notice').textContent").dump());
            usleep(100000);
        }
        throw obscura::Error("the page did not become ready in 30 s: " + url);
    }
    void hover(double x, double y) { page("Input.dispatchMouseEvent", {{"type", "mouseMoved"}, {"x", x}, {"y", y}}); }

private:
    pid_t pid_ = -1;
    int to_ = -1, from_ = -1, next_id_ = 1;
    std::string buffer_, session_;
};

// The uint32 channels of an EXR, exactly (read_exr gives them as normalised floats).
std::map<std::string, std::vector<uint32_t>> read_uint_channels(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw obscura::Error(path + ": cannot read");
    const OIIO::ImageSpec& spec = in->spec();
    std::map<std::string, std::vector<uint32_t>> out;
    for (int c = 0; c < spec.nchannels; ++c) {
        if (spec.channelformat(c) != OIIO::TypeDesc::UINT32) continue;
        std::vector<uint32_t>& v = out[spec.channelnames[c]];
        v.resize(size_t(spec.width) * spec.height);
        if (!in->read_image(0, 0, c, c + 1, OIIO::TypeDesc::UINT32, v.data())) throw obscura::Error(path + ": cannot read " + spec.channelnames[c]);
    }
    return out;
}

// Renders builtin:cornell at 64x48 with --inspect (once per process, per argument set).
struct RenderedRun {
    std::string dir;
    obscura::ExrImage buffers, beauty;
    std::map<std::string, std::vector<uint32_t>> uints;
    json stats;
};
RenderedRun render(const std::string& name, const std::string& flags) {
    RenderedRun r;
    r.dir = fs::temp_directory_path() / ("obscura_inspector_" + std::to_string(getpid()) + "_" + name);
    fs::remove_all(r.dir);
    std::string cmd = kObscura + " render builtin:cornell --size 64x48 --inspect --threads 2 --quiet " + flags + " --out " + r.dir;
    if (std::system(cmd.c_str()) != 0) throw obscura::Error("render failed: " + cmd);
    r.buffers = obscura::read_exr(r.dir + "/buffers.exr");
    r.uints = read_uint_channels(r.dir + "/buffers.exr");
    r.beauty = obscura::read_exr(r.dir + "/beauty.exr");
    r.stats = json::parse(read_file(r.dir + "/stats.json"));
    return r;
}
// Removes the rendered folders when the test program ends.
struct RemoveRuns : ::testing::Environment {
    void TearDown() override {
        fs::remove_all(fs::temp_directory_path() / ("obscura_inspector_" + std::to_string(getpid()) + "_gtao"));
        fs::remove_all(fs::temp_directory_path() / ("obscura_inspector_" + std::to_string(getpid()) + "_hbao"));
    }
};
[[maybe_unused]] ::testing::Environment* const kRemoveRuns = ::testing::AddGlobalTestEnvironment(new RemoveRuns);

const RenderedRun& small_run() {
    static RenderedRun run = render("gtao", "--buffers --ao gtao");
    return run;
}
// A second run for comparison: another AO method, only the AO buffer requested (so passes are culled).
const RenderedRun& second_run() {
    static RenderedRun run = render("hbao", "--buffers AO --ao hbao");
    return run;
}

class InspectorBrowser : public ::testing::Test {
protected:
    void SetUp() override {
        chromium_ = find_chromium();
        if (chromium_.empty())
            OBSCURA_SKIP_UNLESS_REQUIRED("OBSCURA_REQUIRE_BROWSER", "Chromium is absent (apt-get install chromium, or set OBSCURA_CHROMIUM); the page is not tested in a browser");
        profile_ = fs::temp_directory_path() / ("obscura_chromium_" + std::to_string(getpid()) + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(profile_);
        fs::create_directories(profile_);
        browser_ = std::make_unique<Browser>(chromium_, profile_, std::string(OBSCURA_BINARY_DIR) + "/test_inspector_chromium.log");
    }
    void TearDown() override {
        browser_.reset();
        if (!profile_.empty()) fs::remove_all(profile_);
    }
    static std::string url(const RenderedRun& run, const std::string& query) { return "file://" + fs::absolute(run.dir).string() + "/index.html" + query; }
    static std::string url(const std::string& query) { return url(small_run(), query); }
    // The values the pixel panel shows, by channel name, and the pixel it says they are of.
    json shown() {
        return browser_->eval(R"(({ x: +document.getElementById('pixel-xy').dataset.x, y: +document.getElementById('pixel-xy').dataset.y,
            rows: Object.fromEntries([...document.querySelectorAll('#pixel-table tr[data-channel]')].map((r) => [r.dataset.channel, r.querySelector('.v').textContent])) }))");
    }
    void expect_pixel_matches(const json& s, int x, int y) {
        const RenderedRun& run = small_run();
        ASSERT_EQ(s["x"], x);
        ASSERT_EQ(s["y"], y);
        const size_t i = size_t(y) * run.buffers.width + x;
        for (const auto& [name, values] : run.buffers.channels) {
            ASSERT_TRUE(s["rows"].contains(name)) << "the pixel panel has no row for EXR channel " << name;
            if (run.uints.count(name))
                EXPECT_EQ(s["rows"][name], std::to_string(run.uints.at(name)[i])) << name << " at pixel (" << x << ", " << y << ")";
            else
                EXPECT_TRUE(same_value(name, s["rows"][name], values[i])) << "at pixel (" << x << ", " << y << ")";
        }
        for (const auto& [name, values] : run.beauty.channels)
            EXPECT_TRUE(same_value("beauty." + name, s["rows"]["beauty." + name], values[i])) << "at pixel (" << x << ", " << y << ")";
    }
    std::string chromium_, profile_;
    std::unique_ptr<Browser> browser_;
};
}  // namespace

TEST(Inspector, PlanesRoundTripExactlyAndDownsampleToTheBudget) {
    obscura::Scene scene = obscura::load_scene("builtin:cornell");
    obscura::FrameSettings settings;
    settings.width = 96;
    settings.height = 64;
    settings.buffers = {"all"};
    settings.ao.method = obscura::parse_ao_method("gtao");
    obscura::Frame frame(scene, settings);
    frame.render();
    json stats = {{"passes", json::array()}};

    json full = obscura::inspector_data(frame, stats);
    EXPECT_EQ(full["stride"], 1);
    EXPECT_EQ(full["notice"], "");
    const size_t n = size_t(settings.width) * settings.height;
    for (const json& p : full["planes"]) {
        std::vector<uint32_t> words = obscura::decode_plane(p["data"], n);
        const std::string name = p["name"];
        const void* expect = name == "Z" ? (const void*)frame.gb.depth.data.data()
                           : name == "N.Y" ? (const void*)frame.gb.normal[1].data.data()
                           : name == "id" ? (const void*)frame.gb.id.data.data()
                           : name == "AO" ? (const void*)frame.ao.ao.data.data()
                           : name == "beauty.G" ? (const void*)frame.beauty[1].data.data() : nullptr;
        if (expect) {
            EXPECT_EQ(std::memcmp(words.data(), expect, 4 * n), 0) << name << " does not round-trip bit for bit";
        }
    }
    std::set<std::string> groups;
    for (const json& g : full["groups"]) groups.insert(g["name"]);
    for (const char* g : {"beauty", "Z", "P", "N", "albedo", "id", "overdraw", "AO", "AO.raw"}) EXPECT_TRUE(groups.count(g)) << g;

    obscura::InspectorOptions small;
    small.budget_bytes = uint64_t(full["payload_bytes"]) / 5;
    json down = obscura::inspector_data(frame, stats, small);
    const int s = down["stride"];
    EXPECT_GE(s, 2);
    EXPECT_LE(uint64_t(down["payload_bytes"]), small.budget_bytes);
    EXPECT_NE(down["notice"].get<std::string>().find("every " + std::to_string(s)), std::string::npos) << down["notice"];
    const int cw = down["carried"][0], ch = down["carried"][1];
    EXPECT_EQ(cw, (settings.width + s - 1) / s);
    for (const json& p : down["planes"])
        if (p["name"] == "Z") {
            std::vector<uint32_t> words = obscura::decode_plane(p["data"], size_t(cw) * ch);
            for (int y = 0; y < ch; ++y)
                for (int x = 0; x < cw; ++x) {
                    float v;
                    std::memcpy(&v, &words[size_t(y) * cw + x], 4);
                    ASSERT_EQ(v, frame.gb.depth.at(x * s, y * s)) << "carried pixel " << x << ", " << y;
                }
        }

    // A frame over the probe threshold is sized from a sparse probe first, and still fits.
    obscura::InspectorOptions probed = small;
    probed.probe_above_pixels = 1000;
    json est = obscura::inspector_data(frame, stats, probed);
    EXPECT_TRUE(est["full_payload_estimated"]);
    EXPECT_GE(est["stride"].get<int>(), 2);
    EXPECT_LE(uint64_t(est["payload_bytes"]), probed.budget_bytes);
    EXPECT_NE(est["notice"].get<std::string>().find("about"), std::string::npos) << est["notice"];

    // "</script>" in a scene name cannot end the data element early.
    json tricky = full;
    tricky["scene"] = "a</script><b>";
    std::string html = obscura::inspector_html(tricky);
    EXPECT_EQ(page_data(html)["scene"], "a</script><b>");
}

TEST_F(InspectorBrowser, ListsEveryChannelAndShowsTheExrValuesUnderTheMouse) {
    const RenderedRun& run = small_run();
    ASSERT_GT(run.buffers.channels.size(), 10u);
    browser_->open(url("?channel=N"));

    // Every EXR channel belongs to a group with a thumbnail and a place in the channel list.
    json groups = browser_->eval(R"(obscura.runs[0].groups.map((g) => ({ key: g.key, comps: g.components,
        thumb: !!document.querySelector(`#thumbs figure[data-group="${g.key}"]`), option: !!document.querySelector(`#chA option[value="${g.key}"]`) })))");
    std::set<std::string> listed;
    for (const json& g : groups) {
        EXPECT_TRUE(g["thumb"]) << g["key"] << " has no thumbnail";
        EXPECT_TRUE(g["option"]) << g["key"] << " is not in the channel list";
        for (const json& c : g["comps"]) listed.insert(c);
    }
    for (const auto& [name, values] : run.buffers.channels) EXPECT_TRUE(listed.count(name)) << "EXR channel " << name << " is not on the page";

    // Hover two pixels (a covered one and the background corner) with real mouse events.
    for (auto [x, y] : {std::pair{37, 29}, std::pair{0, 0}, std::pair{63, 47}}) {
        json at = browser_->eval("obscura.clientPoint(" + std::to_string(x) + ", " + std::to_string(y) + ")");
        browser_->hover(at["x"], at["y"]);
        expect_pixel_matches(shown(), x, y);
    }

    // The same pixel pinned from the query string, zoomed in with nearest-neighbour pixels.
    browser_->open(url("?channel=Z&pixel=20,30&zoom=8&flags=1"));
    expect_pixel_matches(shown(), 20, 30);
    EXPECT_EQ(browser_->eval("getComputedStyle(document.querySelector('.pane canvas')).imageRendering"), "pixelated");
    EXPECT_EQ(browser_->eval("obscura.state.zoom.s"), 8);
}

TEST_F(InspectorBrowser, DifferenceViewAndPassPanelAgreeWithTheFiles) {
    const RenderedRun& run = small_run();
    browser_->open(url("?channel=AO&b=AO.raw&pixel=30,20"));
    const auto& ao = run.buffers.channels.at("AO");
    const auto& raw = run.buffers.channels.at("AO.raw");
    json cmp = browser_->eval("[...document.querySelectorAll('#cmp-table tr')].map((r) => [...r.cells].map((c) => c.textContent))");
    ASSERT_EQ(cmp.size(), 4u) << cmp.dump();
    const size_t i = size_t(20) * run.buffers.width + 30;
    EXPECT_TRUE(same_value("A", cmp[1][1], ao[i]));
    EXPECT_TRUE(same_value("B", cmp[2][1], raw[i]));
    EXPECT_TRUE(same_value("A-B", cmp[3][1], ao[i] - raw[i]));
    float max_diff = 0.0f;
    for (size_t k = 0; k < ao.size(); ++k) max_diff = std::max(max_diff, std::fabs(ao[k] - raw[k]));
    std::string status = browser_->eval("document.getElementById('status').textContent");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(status, m, std::regex("max \\|A−B\\| ([^,]+),"))) << status;
    EXPECT_NEAR(std::stod(m[1].str()), max_diff, 1e-6 * std::max(1.0f, max_diff)) << status;
    EXPECT_EQ(browser_->eval("document.querySelectorAll('.pane').length"), 3);

    // Load the second run's page through the file input: its AO becomes B, the difference is of the runs.
    const RenderedRun& other = second_run();
    browser_->open(url("?channel=AO&pixel=30,20"));
    std::string input = browser_->page("Runtime.evaluate", {{"expression", "document.getElementById('runfile')"}})["result"]["objectId"];
    browser_->page("DOM.enable", {});
    browser_->page("DOM.setFileInputFiles", {{"objectId", input}, {"files", {fs::absolute(other.dir).string() + "/index.html"}}});
    for (int t = 0; t < 100 && browser_->eval("obscura.runs.length") != 2; ++t) usleep(100000);
    ASSERT_EQ(browser_->eval("obscura.runs.length"), 2) << browser_->eval("document.getElementById('runs').textContent");
    EXPECT_EQ(browser_->eval("obscura.state.b.key"), "1:AO");
    const auto& hbao = other.buffers.channels.at("AO");
    float max_runs = 0.0f;
    for (size_t q = 0; q < ao.size(); ++q) max_runs = std::max(max_runs, std::fabs(ao[q] - hbao[q]));
    status = browser_->eval("document.getElementById('status').textContent");
    ASSERT_TRUE(std::regex_search(status, m, std::regex("max \\|A−B\\| ([^,]+),"))) << status;
    EXPECT_NEAR(std::stod(m[1].str()), max_runs, 1e-6 * std::max(1.0f, max_runs)) << status;
    cmp = browser_->eval("[...document.querySelectorAll('#cmp-table tr')].map((r) => [...r.cells].map((c) => c.textContent))");
    ASSERT_EQ(cmp.size(), 4u) << cmp.dump();
    EXPECT_TRUE(same_value("B (other run)", cmp[2][1], hbao[i]));
    EXPECT_EQ(browser_->eval("document.querySelector('#pixel-table tr[data-channel=\"1:AO\"] .v').textContent"), json(cmp[2][1]));

    // Passes, on both pages: every timed pass of stats.json in order, every culled pass with its reason.
    for (const RenderedRun* r : {&run, &other}) {
        browser_->open(url(*r, ""));
        json rows = browser_->eval("[...document.querySelectorAll('#pass-table tr[data-pass]')].map((r) => ({ name: r.dataset.pass, culled: r.classList.contains('culled'), text: r.textContent }))");
        size_t k = 0;
        for (const json& p : r->stats["passes"]) {
            ASSERT_LT(k, rows.size());
            EXPECT_EQ(rows[k]["name"], p["name"]) << "pass " << k;
            EXPECT_FALSE(rows[k]["culled"]);
            ++k;
        }
        for (const json& c : r->stats["culled_passes"]) {
            bool found = false;
            for (const json& row : rows)
                if (row["name"] == c["name"]) {
                    found = true;
                    EXPECT_TRUE(row["culled"]) << c["name"];
                    EXPECT_NE(row["text"].get<std::string>().find(c["reason"].get<std::string>()), std::string::npos) << row["text"];
                }
            EXPECT_TRUE(found) << "culled pass " << c["name"] << " is not in the pass panel";
        }
    }
    EXPECT_GT(other.stats["culled_passes"].size(), 0u) << "--buffers AO should cull the overdraw count at least";

    // The screenshot, for a human to look at: build dir/test_inspector.png.
    browser_->open(url("?channel=beauty&pixel=30,20&zoom=fit"));
    json shot = browser_->page("Page.captureScreenshot", {{"format", "png"}});
    std::vector<uint8_t> png;
    ASSERT_TRUE(obscura::base64_decode(shot["data"].get<std::string>(), png));
    ASSERT_GT(png.size(), 10000u);
    EXPECT_EQ(std::memcmp(png.data(), "\x89PNG", 4), 0);
    std::ofstream(std::string(OBSCURA_BINARY_DIR) + "/test_inspector.png", std::ios::binary).write((const char*)png.data(), std::streamsize(png.size()));
}
