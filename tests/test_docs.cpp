// The tables the docs copy from the code: README.md's buffer table is frame/planes.cpp's plane
// table, its option list is apps/cli/render_options.cpp's option table (`make options`), and
// ARCHITECTURE.md's list of rules is frame_rules(). Each failure prints what the doc
// should say.
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apps/cli/render_options.h"
#include "frame/frame.h"
#include "frame/planes.h"

using namespace obscura;

namespace {
std::string read_doc(const std::string& name) {
    std::ifstream in(std::string(OBSCURA_SOURCE_DIR) + "/" + name);
    EXPECT_TRUE(in) << name;
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// The lines from the first one starting with `first` up to (not including) the next empty line.
std::string block_from(const std::string& doc, const std::string& first) {
    size_t a = doc.find("\n" + first);
    if (a == std::string::npos) return "";
    ++a;
    size_t b = doc.find("\n\n", a);
    return doc.substr(a, b == std::string::npos ? std::string::npos : b + 1 - a);
}

// Markdown to the plain text frame_rules() prints: no backticks, ASCII signs.
std::string plain(std::string s) {
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '`') continue;
        if (s.compare(i, 2, "\xc3\x97") == 0) { out += 'x'; ++i; continue; }      // multiplication sign
        if (s.compare(i, 3, "\xe2\x88\x92") == 0) { out += '-'; i += 2; continue; }  // minus sign
        out += s[i];
    }
    return out;
}
}  // namespace

TEST(Docs, ReadmeBufferTableIsThePlaneTable) {
    const std::string table = block_from(read_doc("README.md"), "| buffer | EXR channels |");
    EXPECT_EQ(table, buffer_table_markdown()) << "README.md's buffer table should read:\n" << buffer_table_markdown();
}

TEST(Docs, ReadmeOptionListIsTheOptionTable) {
    const std::string readme = read_doc("README.md");
    EXPECT_EQ(with_render_options_markdown(readme), readme)
        << "README.md's option list differs from the option table: run `make options`; it should read:\n"
        << render_options_markdown();
}

TEST(Docs, PlaneTableCoversEveryBufferAndChannel) {
    // Every G-buffer channel is a row; every --buffers name is a row that a pass writes.
    for (const ChannelInfo& c : gbuffer_channels()) {
        const PlaneInfo* p = find_plane(c.name);
        ASSERT_NE(p, nullptr) << c.name;
        EXPECT_EQ(p->channel, c.channel);
        EXPECT_EQ(p->bytes_per_pixel, size_t(components(c.channel)) * 4);
    }
    for (const BufferInfo& b : buffer_names()) {
        const PlaneInfo* p = find_plane(b.name);
        ASSERT_NE(p, nullptr) << b.name;
        EXPECT_FALSE(p->producer.empty()) << b.name;
        EXPECT_EQ(p->exr_names.size() * 4, p->bytes_per_pixel) << b.name;
        EXPECT_TRUE(p->channel || p->storage) << b.name << " has no storage";
    }
}

TEST(Docs, ArchitectureRulesAreFrameRules) {
    const std::string doc = read_doc("ARCHITECTURE.md");
    const std::string list = block_from(doc, "1. ");
    // Items "N. text", continuation lines indented; joined with single spaces.
    std::vector<std::string> items;
    std::istringstream lines(list);
    for (std::string line; std::getline(lines, line);) {
        size_t dot = line.find(". ");
        const bool numbered = !line.empty() && line[0] != ' ' && dot != std::string::npos && dot > 0 &&
                              line.find_first_not_of("0123456789") == dot;
        if (numbered) {
            items.push_back(line.substr(dot + 2));
        } else if (!items.empty()) {
            items.back() += " " + line.substr(line.find_first_not_of(' '));
        }
    }
    const std::vector<std::string> rules = frame_rules();
    std::string expected;
    for (size_t i = 0; i < rules.size(); ++i) expected += std::to_string(i + 1) + ". " + rules[i] + "\n";
    ASSERT_EQ(items.size(), rules.size()) << "ARCHITECTURE.md's rules should be (up to backticks):\n" << expected;
    for (size_t i = 0; i < rules.size(); ++i) EXPECT_EQ(plain(items[i]), rules[i]) << "rule " << i + 1;
}
