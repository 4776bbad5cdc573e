// apps/cli/args.h, the command line's one flag reader: flags, values and positionals, the usage
// errors, and the number parsers' ranges. Expected values follow strtol's and strtof's grammar,
// not a run of the reader.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apps/cli/args.h"
#include "core/error.h"

using namespace obscura;


TEST(Args, ReadsFlagsValuesAndPositionals) {
    ArgReader r({"scene.gltf", "--size", "64x32", "--ao=gtao", "-v", "--out="});
    ASSERT_TRUE(r.next());
    EXPECT_EQ(r.name(), "scene.gltf");
    EXPECT_FALSE(r.is_flag());
    ASSERT_TRUE(r.next());
    EXPECT_TRUE(r.is("--size"));
    EXPECT_TRUE(r.is_flag());
    EXPECT_FALSE(r.has_inline_value());
    EXPECT_EQ(r.value(), "64x32");  // the next argument, consumed
    ASSERT_TRUE(r.next());
    EXPECT_TRUE(r.is("--ao"));  // "=value" split off the name
    EXPECT_TRUE(r.has_inline_value());
    EXPECT_EQ(r.value(), "gtao");
    ASSERT_TRUE(r.next());
    EXPECT_TRUE(r.is("-v"));
    EXPECT_TRUE(r.is_flag());
    ASSERT_TRUE(r.next());
    EXPECT_TRUE(r.is("--out"));
    EXPECT_TRUE(r.has_inline_value());
    EXPECT_EQ(r.value(), "");  // an explicit empty value is a value
    EXPECT_FALSE(r.next());
    EXPECT_FALSE(r.next());  // stays at the end
}

TEST(Args, OnlyDoubleDashFlagsSplitAtEquals) {
    ArgReader r({"-x=1", "a=b", "--k=v=w"});
    ASSERT_TRUE(r.next());
    EXPECT_EQ(r.name(), "-x=1");
    ASSERT_TRUE(r.next());
    EXPECT_EQ(r.name(), "a=b");
    ASSERT_TRUE(r.next());
    EXPECT_EQ(r.name(), "--k");
    EXPECT_EQ(r.value(), "v=w");  // split at the first '='
}

TEST(Args, AMissingValueIsAUsageError) {
    ArgReader r({"--size"});
    ASSERT_TRUE(r.next());
    try {
        r.value();
        FAIL() << "no UsageError";
    } catch (const UsageError& e) {
        EXPECT_EQ(std::string(e.what()), "--size needs a value");
    }
    // A UsageError is an Error (the CLI maps it to exit 1, other Errors to 2).
    ArgReader s({"--n"});
    ASSERT_TRUE(s.next());
    EXPECT_THROW(s.value(), Error);
}

TEST(Args, OptionalValueIsTakenOnlyWhenAccepted) {
    const auto is_number = [](const std::string& v) { return !v.empty() && std::isdigit((unsigned char)v[0]); };
    ArgReader r({"--inspect", "3", "--inspect", "--next", "--inspect=x", "--inspect"});
    ASSERT_TRUE(r.next());
    const std::string* v = r.optional_value(is_number);
    ASSERT_NE(v, nullptr);
    EXPECT_EQ(*v, "3");
    ASSERT_TRUE(r.next());
    EXPECT_EQ(r.optional_value(is_number), nullptr);  // "--next" is not its value...
    ASSERT_TRUE(r.next());
    EXPECT_TRUE(r.is("--next"));  // ... and is read as the next flag
    ASSERT_TRUE(r.next());
    v = r.optional_value(is_number);  // an inline value is taken whatever it is
    ASSERT_NE(v, nullptr);
    EXPECT_EQ(*v, "x");
    ASSERT_TRUE(r.next());
    EXPECT_EQ(r.optional_value(is_number), nullptr);  // nothing after the last argument
    EXPECT_FALSE(r.next());
}

TEST(Args, ParseIntTakesWholeNumbersInTheClosedRange) {
    EXPECT_EQ(parse_int("--n", "1", 1, 10), 1);
    EXPECT_EQ(parse_int("--n", "10", 1, 10), 10);
    EXPECT_EQ(parse_int("--n", "-3", -5, 5), -3);
    EXPECT_EQ(parse_int("--n", "+7", 0, 9), 7);  // strtol's optional sign
    for (const char* bad : {"0", "11", "", "1.5", "3x", "x3", "1e1", " "}) EXPECT_THROW(parse_int("--n", bad, 1, 10), UsageError) << bad;
    try {
        parse_int("--samples", "0", 1, 64);
        FAIL() << "no UsageError";
    } catch (const UsageError& e) {
        EXPECT_EQ(std::string(e.what()), "--samples: expected a whole number from 1 to 64, got '0'");
    }
}

TEST(Args, ParseFloatTakesFiniteNumbersInTheClosedRange) {
    EXPECT_EQ(parse_float("--r", "0.5", 0.0f, 1.0f), 0.5f);
    EXPECT_EQ(parse_float("--r", "1", 0.0f, 1.0f), 1.0f);
    EXPECT_EQ(parse_float("--r", "0", 0.0f, 1.0f), 0.0f);
    EXPECT_EQ(parse_float("--r", "2.5e-1", 0.0f, 1.0f), 0.25f);
    for (const char* bad : {"-0.1", "1.01", "", "nan", "inf", "0.5x", "x"})
        EXPECT_THROW(parse_float("--r", bad, 0.0f, 1.0f), UsageError) << bad;
    // Infinity is refused even when the range is unbounded.
    const float big = std::numeric_limits<float>::max();
    EXPECT_THROW(parse_float("--r", "inf", -big, big), UsageError);
    EXPECT_THROW(parse_float("--r", "1e39", -big, big), UsageError);  // overflows float: strtof gives inf
}

TEST(Args, ParseSizeIsWidthXHeight) {
    int w = 0, h = 0;
    parse_size("--size", "640x480", 4096, w, h);
    EXPECT_EQ(w, 640);
    EXPECT_EQ(h, 480);
    parse_size("--size", "1x4096", 4096, w, h);
    EXPECT_EQ(w, 1);
    EXPECT_EQ(h, 4096);
    for (const char* bad : {"640", "640x", "x480", "0x10", "10x0", "4097x1", "10X10", "10x10x10", "-1x5"})
        EXPECT_THROW(parse_size("--size", bad, 4096, w, h), UsageError) << bad;
}

TEST(Args, CommonSwitchIsRemovedEverywhere) {
    std::vector<std::string> args{"--allow-external-uris", "a", "--allow-external-uris", "--x", "--allow-external-uris=1"};
    EXPECT_TRUE(take_common_switch(args, "--allow-external-uris"));
    EXPECT_EQ(args, (std::vector<std::string>{"a", "--x", "--allow-external-uris=1"}));
    EXPECT_FALSE(take_common_switch(args, "--allow-external-uris"));
    EXPECT_EQ(args.size(), 3u);
}

TEST(Args, SplitListSplitsAtCommas) {
    EXPECT_EQ(split_list("a,b,c"), (std::vector<std::string>{"a", "b", "c"}));
    EXPECT_EQ(split_list("one"), (std::vector<std::string>{"one"}));
    EXPECT_EQ(split_list("a,,b"), (std::vector<std::string>{"a", "", "b"}));
    EXPECT_TRUE(split_list("").empty());
}

