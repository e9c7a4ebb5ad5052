// Ring buffer used by the ISR-driven serial queues.
#include <gtest/gtest.h>

extern "C" {
#include "ring.h"
}

TEST(Ring, FifoOrderAndFull) {
    uint8_t mem[8];
    ring_t r = RING_INIT(mem);
    EXPECT_EQ(ring_get(&r), -1);
    for (int i = 0; i < 8; i++) EXPECT_TRUE(ring_put(&r, (uint8_t)i));
    EXPECT_FALSE(ring_put(&r, 99));  // full: refused, nothing overwritten
    EXPECT_EQ(ring_free(&r), 0u);
    for (int i = 0; i < 8; i++) EXPECT_EQ(ring_get(&r), i);
    EXPECT_EQ(ring_get(&r), -1);
}

TEST(Ring, Capacity256Wraps) {
    static uint8_t mem[256];
    ring_t r = RING_INIT(mem);
    for (int round = 0; round < 3; round++) {
        for (int i = 0; i < 256; i++) ASSERT_TRUE(ring_put(&r, (uint8_t)(i + round)));
        EXPECT_FALSE(ring_put(&r, 0));
        EXPECT_EQ(ring_used(&r), 256u);
        for (int i = 0; i < 256; i++) ASSERT_EQ(ring_get(&r), (uint8_t)(i + round));
    }
}
