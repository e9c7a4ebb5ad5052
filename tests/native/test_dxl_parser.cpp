// The byte-at-a-time status parser: header in garbage, bounded length,
// checksum, never past its buffer.
#include <gtest/gtest.h>

#include <vector>

extern "C" {
#include "dxl_parser.h"
}

using Bytes = std::vector<uint8_t>;

// Feeds bytes; returns the events that were not DXL_PARSE_MORE.
static std::vector<dxl_parse_event_t> feed(dxl_parser_t *p, const Bytes &b) {
    std::vector<dxl_parse_event_t> ev;
    for (uint8_t c : b) {
        dxl_parse_event_t e = dxl_parser_feed(p, c);
        if (e != DXL_PARSE_MORE) ev.push_back(e);
    }
    return ev;
}

TEST(DxlParser, StatusWorkedExample) {
    dxl_parser_t p;
    dxl_parser_reset(&p);
    auto ev = feed(&p, {0xFF, 0xFF, 0x01, 0x04, 0x00, 0x00, 0x02, 0xF8});
    ASSERT_EQ(ev, (std::vector<dxl_parse_event_t>{DXL_PARSE_PACKET}));
    EXPECT_EQ(p.id, 1);
    EXPECT_EQ(p.err, 0);
    ASSERT_EQ(p.n_params, 2);
    EXPECT_EQ(p.params[0] | p.params[1] << 8, 512);
}

TEST(DxlParser, FindsHeaderInGarbageAndTripleFF) {
    dxl_parser_t p;
    dxl_parser_reset(&p);
    auto ev = feed(&p, {0x00, 0x13, 0xFF, 0x7E, 0xFF, 0xFF, 0xFF, 0xFF,
                        0x01, 0x04, 0x00, 0x00, 0x02, 0xF8});
    ASSERT_EQ(ev, (std::vector<dxl_parse_event_t>{DXL_PARSE_PACKET}));
    EXPECT_EQ(p.id, 1);
    EXPECT_EQ(p.params[1], 0x02);
}

TEST(DxlParser, BadChecksumIsReportedAndNextPacketParses) {
    dxl_parser_t p;
    dxl_parser_reset(&p);
    auto ev = feed(&p, {0xFF, 0xFF, 0x01, 0x04, 0x00, 0x00, 0x02, 0xF9,
                        0xFF, 0xFF, 0x02, 0x02, 0x00, 0xFB});
    ASSERT_EQ(ev, (std::vector<dxl_parse_event_t>{DXL_PARSE_BAD_CHECKSUM, DXL_PARSE_PACKET}));
    EXPECT_EQ(p.id, 2);
    EXPECT_EQ(p.n_params, 0);
}

TEST(DxlParser, LengthBelowTwoOrTooLongIsRefused) {
    dxl_parser_t p;
    dxl_parser_reset(&p);
    EXPECT_EQ(feed(&p, {0xFF, 0xFF, 0x01, 0x01}), (std::vector<dxl_parse_event_t>{DXL_PARSE_BAD_LENGTH}));
    dxl_parser_reset(&p);
    // LEN 0xC8: 198 parameters do not fit; nothing is stored, and the parser
    // is back to hunting at once.
    p.params[DXL_PARSER_PARAMS_MAX - 1] = 0x5A;
    EXPECT_EQ(feed(&p, {0xFF, 0xFF, 0x01, 0xC8}), (std::vector<dxl_parse_event_t>{DXL_PARSE_BAD_LENGTH}));
    Bytes junk(300, 0xAB);
    EXPECT_TRUE(feed(&p, junk).empty());
    EXPECT_EQ(p.params[DXL_PARSER_PARAMS_MAX - 1], 0x5A);
    // Largest that fits: LEN = max + 2.
    Bytes pkt{0xFF, 0xFF, 0x05, (uint8_t)(DXL_PARSER_PARAMS_MAX + 2), 0x00};
    uint8_t sum = (uint8_t)(0x05 + DXL_PARSER_PARAMS_MAX + 2);
    for (unsigned i = 0; i < DXL_PARSER_PARAMS_MAX; i++) {
        pkt.push_back((uint8_t)i);
        sum = (uint8_t)(sum + i);
    }
    pkt.push_back((uint8_t)~sum);
    EXPECT_EQ(feed(&p, pkt), (std::vector<dxl_parse_event_t>{DXL_PARSE_PACKET}));
    EXPECT_EQ(p.n_params, DXL_PARSER_PARAMS_MAX);
}

TEST(DxlParser, HeaderInsideABadLengthIsNotLost) {
    // "FF FF 05" noise, then a real status: the FF read as LEN starts the header.
    dxl_parser_t p;
    dxl_parser_reset(&p);
    auto ev = feed(&p, {0xFF, 0xFF, 0x05, 0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC});
    ASSERT_EQ(ev, (std::vector<dxl_parse_event_t>{DXL_PARSE_BAD_LENGTH, DXL_PARSE_PACKET}));
    EXPECT_EQ(p.id, 1);
}

TEST(DxlParser, BusyOnlyInsideAPacket) {
    dxl_parser_t p;
    dxl_parser_reset(&p);
    EXPECT_FALSE(dxl_parser_busy(&p));
    feed(&p, {0xFF, 0xFF, 0x01});
    EXPECT_TRUE(dxl_parser_busy(&p));
    feed(&p, {0x02, 0x00, 0xFC});
    EXPECT_FALSE(dxl_parser_busy(&p));
}
