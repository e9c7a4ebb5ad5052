// Line assembly, tokenising and number parsing of the host link (cmd.c).
#include <gtest/gtest.h>

#include <string>
#include <vector>

extern "C" {
#include "cmd.h"
}

namespace {

struct Fed {
    std::vector<cmd_feed_t> results;
    std::vector<std::string> lines;
};

Fed feed(cmd_lineasm_t &la, const std::string &bytes)
{
    Fed f;
    for (unsigned char c : bytes) {
        cmd_feed_t r = cmd_feed(&la, c);
        if (r != CMD_FEED_NONE) f.results.push_back(r);
        if (r == CMD_FEED_LINE) f.lines.emplace_back(la.buf);
    }
    return f;
}

TEST(CmdLine, EveryTerminatorEndsOneLine)
{
    for (const char *eol : {"\n", "\r\n", "\r"}) {
        cmd_lineasm_t la;
        cmd_lineasm_reset(&la);
        Fed f = feed(la, std::string("version") + eol + "status" + eol);
        ASSERT_EQ(f.lines.size(), 2u) << "terminator " << (int)eol[0];
        EXPECT_EQ(f.lines[0], "version");
        EXPECT_EQ(f.lines[1], "status");
    }
}

TEST(CmdLine, CrLfIsNotTwoLinesButCrCrIsAnEmptyOne)
{
    cmd_lineasm_t la;
    cmd_lineasm_reset(&la);
    Fed f = feed(la, "a\r\nb\r\r\n\nc\n");
    ASSERT_EQ(f.lines.size(), 3u);
    EXPECT_EQ(f.lines[2], "c");
}

TEST(CmdLine, EmptyAndBlankLinesAreIgnored)
{
    cmd_lineasm_t la;
    cmd_lineasm_reset(&la);
    Fed f = feed(la, "\n\n   \t \r\n");
    EXPECT_TRUE(f.results.empty());
}

TEST(CmdLine, SixtyThreeCharactersFitSixtyFourDoNot)
{
    cmd_lineasm_t la;
    cmd_lineasm_reset(&la);
    std::string ok(CMD_LINE_MAX, 'a'), bad(CMD_LINE_MAX + 1, 'b');
    Fed f = feed(la, ok + "\n" + bad + "\n" + "next\n");
    ASSERT_EQ(f.results.size(), 3u);
    EXPECT_EQ(f.results[0], CMD_FEED_LINE);
    EXPECT_EQ(f.results[1], CMD_FEED_TOO_LONG);
    EXPECT_EQ(f.results[2], CMD_FEED_LINE);
    EXPECT_EQ(f.lines[0], ok);
    EXPECT_EQ(f.lines[1], "next");  // nothing of the long line leaks into the next
}

TEST(CmdLine, BangHaltsAndDiscardsTheLineBeingTyped)
{
    cmd_lineasm_t la;
    cmd_lineasm_reset(&la);
    Fed f = feed(la, "walk 40 2!0 1\nstatus\n");
    ASSERT_EQ(f.results.size(), 3u);
    EXPECT_EQ(f.results[0], CMD_FEED_HALT);
    // After the halt, "0 1" is a new line of its own.
    EXPECT_EQ(f.lines[0], "0 1");
    EXPECT_EQ(f.lines[1], "status");
}

TEST(CmdLine, QuestionMarkReportsWithoutBreakingTheLine)
{
    cmd_lineasm_t la;
    cmd_lineasm_reset(&la);
    Fed f = feed(la, "ver?sion\n");
    ASSERT_EQ(f.results.size(), 2u);
    EXPECT_EQ(f.results[0], CMD_FEED_STATUS);
    EXPECT_EQ(f.lines[0], "version");
}

TEST(CmdLine, BangClearsAnOverlongLine)
{
    cmd_lineasm_t la;
    cmd_lineasm_reset(&la);
    Fed f = feed(la, std::string(100, 'x') + "!ok\n");
    ASSERT_EQ(f.results.size(), 2u);
    EXPECT_EQ(f.results[0], CMD_FEED_HALT);
    EXPECT_EQ(f.lines[0], "ok");
}

TEST(CmdTokens, SplitsOnSpacesAndTabs)
{
    char line[] = "  walk\t40  20 \t1.5 ";
    char *argv[CMD_MAX_ARGS];
    ASSERT_EQ(cmd_tokenize(line, argv), 4);
    EXPECT_STREQ(argv[0], "walk");
    EXPECT_STREQ(argv[1], "40");
    EXPECT_STREQ(argv[2], "20");
    EXPECT_STREQ(argv[3], "1.5");
}

TEST(CmdTokens, TooManyWordsAreFlagged)
{
    char line[] = "a b c d e f g h i";
    char *argv[CMD_MAX_ARGS];
    EXPECT_EQ(cmd_tokenize(line, argv), CMD_MAX_ARGS + 1);
    char ok[] = "a b c d e f g h";
    EXPECT_EQ(cmd_tokenize(ok, argv), CMD_MAX_ARGS);
}

TEST(CmdNumbers, FixedPointWithRounding)
{
    struct Case { const char *s; uint8_t dec; int32_t want; } cases[] = {
        {"12", 1, 120},   {"-12.5", 1, -125}, {"+3", 2, 300},   {".5", 1, 5},
        {"7.", 0, 7},     {"1.25", 1, 13},    {"-1.25", 1, -13}, {"1.249", 1, 12},
        {"0.001", 3, 1},  {"-0", 0, 0},       {"2.0449", 2, 204}, {"359.99", 2, 35999},
    };
    for (const auto &c : cases) {
        int32_t v = 12345;
        ASSERT_TRUE(cmd_parse_fixed(c.s, c.dec, &v)) << c.s;
        EXPECT_EQ(v, c.want) << c.s;
    }
}

TEST(CmdNumbers, GarbageIsRefusedAndLeavesTheOutputAlone)
{
    for (const char *s : {"", "-", "+", ".", "1..2", "1.2.3", "abc", "12a", "1e3", "--1", " 1", "0x10",
                          "99999999999", "1,5"}) {
        int32_t v = 777;
        EXPECT_FALSE(cmd_parse_fixed(s, 1, &v)) << s;
        EXPECT_EQ(v, 777) << s;
    }
}

TEST(CmdNumbers, IntegersRefuseFractions)
{
    int32_t v = 0;
    EXPECT_TRUE(cmd_parse_int("253", &v));
    EXPECT_EQ(v, 253);
    EXPECT_TRUE(cmd_parse_int("-4", &v));
    EXPECT_EQ(v, -4);
    EXPECT_FALSE(cmd_parse_int("4.0", &v));
    EXPECT_EQ(v, -4);
}

}  // namespace
