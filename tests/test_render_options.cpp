// The option table (apps/cli/render_options.h) against what it makes: the command line's parser
// and --help, README's list. (python/tests/test_module.py checks the Python keywords against the
// command line, entry by entry.) Each default is checked against the settings struct it is read
// from, each range against out_of_range_message's words.
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apps/cli/render_options.h"
#include "core/error.h"

namespace {
using namespace obscura;

RenderCommand parse(std::vector<std::string> args) {
    args.insert(args.begin(), "builtin:cornell");
    return parse_render_command("render", args);
}
std::string usage_error(const std::vector<std::string>& args) {
    try {
        parse(args);
    } catch (const UsageError& e) {
        return e.what();
    }
    return "";
}

// Every setting an option can write, as text: two commands that print the same set the same.
std::string describe(const RenderCommand& c) {
    const FrameSettings& f = c.frame;
    const AoSettings& a = f.ao;
    const EffectOverrides& e = c.effects;
    std::ostringstream s;
    s << f.width << 'x' << f.height << " camera " << f.camera << " pipeline " << int(f.pipeline) << " culling " << int(f.light_culling)
      << " lights " << f.extra_lights << " ssaa " << f.ssaa << " format " << int(f.gbuffer_format) << " cull " << f.no_cull
      << " finite " << f.check_finite << " key " << f.default_light << " buffers " << f.buffers.size() << " ao " << int(a.method)
      << ' ' << a.samples << ' ' << a.hybrid_rays << ' ' << a.layers << ' ' << a.layer_separation << ' ' << a.thickness << ' '
      << a.guard_band << ' ' << a.target_error << ' ' << a.max_samples << ' ' << a.resolution << " effects " << e.ao.has_value()
      << e.ao_samples.has_value() << e.ao_radius.has_value() << e.ambient.has_value() << " out " << c.common.out << " threads "
      << c.common.threads << " quiet " << c.common.quiet << " inspect " << c.inspect << " pixel " << c.pixel_x << ',' << c.pixel_y
      << " given " << c.target_error_given << c.max_samples_given << " write " << c.write_buffers;
    return s.str();
}

const RenderOption& option(const std::string& flag) {
    const RenderOption* o = find_render_option_by_flag(flag);
    if (!o) throw std::runtime_error("no option " + flag);
    return *o;
}
}  // namespace

TEST(RenderOptions, EachFlagAndKeywordIsDeclaredOnceAndTheKeywordIsTheFlagsName) {
    std::set<std::string> flags, keywords;
    for (const RenderOption& o : render_options()) {
        EXPECT_TRUE(flags.insert(o.flag).second) << o.flag << " twice";
        ASSERT_NE(o.apply, nullptr) << o.flag;
        EXPECT_FALSE(o.help.empty()) << o.flag;
        if (o.keyword.empty()) continue;
        EXPECT_TRUE(keywords.insert(o.keyword).second) << o.keyword << " twice";
        std::string expected = o.flag.substr(2);
        for (char& ch : expected) ch = ch == '-' ? '_' : ch;
        EXPECT_EQ(o.keyword, expected);
        EXPECT_FALSE(o.python_default.empty()) << o.flag;
        EXPECT_EQ(find_render_option_by_keyword(o.keyword), &o);
    }
}

TEST(RenderOptions, DefaultsAreTheSettingsStructs) {
    const FrameSettings fs;
    const AoSettings ao;
    EXPECT_EQ(option("--size").default_text, std::to_string(fs.width) + "x" + std::to_string(fs.height));
    EXPECT_EQ(option("--size").python_default, "(" + std::to_string(fs.width) + ", " + std::to_string(fs.height) + ")");
    EXPECT_EQ(option("--ao-hybrid-rays").default_text, std::to_string(ao.hybrid_rays));
    EXPECT_EQ(option("--ao-layers").python_default, std::to_string(ao.layers));
    EXPECT_EQ(option("--ao-guard-band").python_default, std::to_string(ao.guard_band));
    EXPECT_EQ(option("--ao-max-samples").default_text, std::to_string(ao.max_samples));
    EXPECT_EQ(option("--lights").python_default, std::to_string(fs.extra_lights));
    EXPECT_EQ(option("--ssaa").python_default, std::to_string(fs.ssaa));
    EXPECT_EQ(option("--pipeline").python_default, std::string("'") + pipeline_name(fs.pipeline) + "'");
    EXPECT_EQ(option("--light-culling").default_text, light_culling_name(fs.light_culling));
    EXPECT_EQ(option("--gbuffer-format").default_text, gbuffer_format_name(fs.gbuffer_format));
    EXPECT_EQ(option("--ao-resolution").default_text, ao_resolution_name(ao.resolution));
    EXPECT_NE(option("--ao-samples").default_text.find(std::to_string(ao.samples)), std::string::npos);
}

TEST(RenderOptions, GivingTheDefaultChangesNothing) {
    for (const RenderOption& o : render_options()) {
        const bool has_value_default = o.python_default != "None" && !o.python_default.empty() && o.kind != OptionKind::Switch;
        if (!has_value_default) continue;
        SCOPED_TRACE(o.flag + " " + o.default_text);
        std::vector<std::string> given = o.needs;
        given.insert(given.end(), {o.flag, o.default_text});
        EXPECT_EQ(describe(parse(given)), describe(parse(o.needs)));
    }
}

TEST(RenderOptions, BothEndsAreAcceptedAndOnePastIsRefusedInOutOfRangeMessagesWords) {
    int ranged = 0;
    for (const RenderOption& o : render_options()) {
        if (!o.range) continue;
        ++ranged;
        SCOPED_TRACE(o.flag);
        EXPECT_STREQ(o.range->flag, o.flag.c_str());
        for (int v : {o.range->lo, o.range->hi}) {
            std::vector<std::string> args = o.needs;
            args.insert(args.end(), {o.flag, std::to_string(v)});
            EXPECT_EQ(usage_error(args), "") << v;
        }
        for (long long v : {(long long)o.range->lo - 1, (long long)o.range->hi + 1}) {
            std::vector<std::string> args = o.needs;
            args.insert(args.end(), {o.flag, std::to_string(v)});
            const std::string words = out_of_range_message(*o.range, std::to_string(v));
            const std::string head = words.substr(0, words.find(", got"));  // before a context such as "for --ao gtao"
            const std::string message = usage_error(args);
            EXPECT_EQ(message.rfind(head, 0), 0u) << message << "\nexpected to start with: " << head;
            EXPECT_EQ(message.substr(message.size() - words.size() + words.find(", got")), words.substr(words.find(", got")));
        }
    }
    EXPECT_GE(ranged, 8);  // samples, hybrid rays, layers, guard band, max samples, lights, ssaa, threads, camera
}

TEST(RenderOptions, ASwitchTakesNoValue) {
    EXPECT_EQ(usage_error({"--no-cull=yes"}), "--no-cull takes no value");
    EXPECT_TRUE(parse({"--no-cull"}).frame.no_cull);
}

TEST(RenderOptions, HelpShowsEveryOptionWithItsDefaultAndRange) {
    const std::string help = render_help();
    for (const RenderOption& o : render_options()) {
        SCOPED_TRACE(o.flag);
        EXPECT_NE(help.find("\n  " + o.flag + (o.metavar.empty() ? "" : " " + o.metavar)), std::string::npos);
        EXPECT_NE(help.find(o.help.substr(0, o.help.find('\n'))), std::string::npos);
        if (o.range) {  // as lo..hi, or as the metavar's choice (1|2)
            const std::string lo = std::to_string(o.range->lo), hi = std::to_string(o.range->hi);
            EXPECT_TRUE((o.metavar + " " + o.help).find(lo + ".." + hi) != std::string::npos || o.metavar == lo + "|" + hi) << o.help;
        }
        if (!o.keyword.empty() && o.python_default != "None" && o.kind != OptionKind::Switch) {
            EXPECT_NE(o.help.find(o.default_text), std::string::npos) << o.help;
        }
    }
    // Every group heading once, in the order the table lists them.
    size_t at = 0;
    for (const char* group : {"Image:", "Input:", "Output:", "Ambient occlusion:", "Lighting:", "Pipeline:", "Frame graph:", "Execution:"}) {
        const size_t found = help.find(std::string("\n") + group + "\n", at);
        EXPECT_NE(found, std::string::npos) << group;
        at = found == std::string::npos ? at : found;
    }
}

TEST(RenderOptions, TheDocstringHasEveryKeywordWithDefaultRangeAndFlag) {
    const std::string doc = render_options_docstring();
    const std::string signature = render_options_signature();
    for (const RenderOption& o : render_options()) {
        if (o.keyword.empty()) {
            EXPECT_EQ(doc.find("  " + o.flag.substr(2) + " "), std::string::npos) << o.flag << " is command line only";
            continue;
        }
        SCOPED_TRACE(o.keyword);
        EXPECT_NE(signature.find(", " + o.keyword + "=" + o.python_default), std::string::npos) << signature;
        const size_t found = ("\n" + doc).find("\n  " + o.keyword + "  ");  // "  name  text...", the first line
        ASSERT_NE(found, std::string::npos) << doc;
        const size_t entry = found;
        size_t next = doc.find("\n  ", entry + 2);  // the next entry: a line indented by two, not more
        while (next != std::string::npos && doc[next + 3] == ' ') next = doc.find("\n  ", next + 1);
        std::string block = doc.substr(entry, next == std::string::npos ? std::string::npos : next - entry);
        for (size_t nl = block.find('\n'); nl != std::string::npos; nl = block.find('\n')) {
            const size_t end = block.find_first_not_of(' ', nl + 1);
            block.replace(nl, end - nl, " ");
        }
        EXPECT_NE(block.find("Default " + o.python_default), std::string::npos) << block;
        EXPECT_NE(block.find("Flag " + o.flag + "."), std::string::npos) << block;
        if (!o.range_text.empty()) {
            EXPECT_NE(block.find("Range " + o.range_text), std::string::npos) << block;
        }
    }
}

TEST(RenderOptions, TheMarkdownHasARowPerOptionAndReplacesOnlyItsBlock) {
    const std::string md = render_options_markdown();
    size_t rows = 0;
    for (size_t at = md.find("\n| `"); at != std::string::npos; at = md.find("\n| `", at + 1)) ++rows;
    EXPECT_EQ(rows, render_options().size());
    for (const RenderOption& o : render_options()) EXPECT_NE(md.find("| `" + o.flag), std::string::npos) << o.flag;
    const std::string doc = std::string("before\n") + kReadmeOptionsBegin + "\nold list\n" + kReadmeOptionsEnd + "\nafter\n";
    EXPECT_EQ(with_render_options_markdown(doc), std::string("before\n") + kReadmeOptionsBegin + "\n" + md + kReadmeOptionsEnd + "\nafter\n");
    EXPECT_THROW(with_render_options_markdown("no markers"), Error);
}
