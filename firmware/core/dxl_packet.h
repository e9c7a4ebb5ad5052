/*
 * dxl_packet.h - Dynamixel protocol 1.0 instruction packets (AX-12).
 *
 * Packet: FF FF ID LEN INST P1..PN CK, LEN = N + 2,
 * CK = ~(ID + LEN + INST + sum(P)) & 0xFF.
 * Every builder writes into a caller buffer of `cap` bytes and returns the
 * packet length, or 0 (nothing usable written) when an argument is invalid or
 * the packet does not fit.
 */
#ifndef DXL_PACKET_H
#define DXL_PACKET_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define DXL_BROADCAST_ID 0xFEu
#define DXL_MAX_ID 0xFDu            /* 253: highest unicast ID */
#define DXL_HEADER_BYTES 4u         /* FF FF ID LEN */
#define DXL_OVERHEAD_BYTES 6u       /* header + INST/ERR + CK */
#define DXL_PACKET_MAX_BYTES 255u   /* LEN is one byte; we never build more */

/* Instructions */
#define DXL_INST_PING 0x01u
#define DXL_INST_READ 0x02u
#define DXL_INST_WRITE 0x03u
#define DXL_INST_REG_WRITE 0x04u
#define DXL_INST_ACTION 0x05u
#define DXL_INST_RESET 0x06u
#define DXL_INST_SYNC_WRITE 0x83u

/* AX-12A control table addresses used by the driver */
#define DXL_ADDR_MODEL 0u
#define DXL_ADDR_FIRMWARE 2u
#define DXL_ADDR_ID 3u
#define DXL_ADDR_BAUD 4u
#define DXL_ADDR_RETURN_DELAY 5u
#define DXL_ADDR_CW_LIMIT 6u
#define DXL_ADDR_CCW_LIMIT 8u
#define DXL_ADDR_TEMP_LIMIT 11u
#define DXL_ADDR_MIN_VOLT 12u
#define DXL_ADDR_MAX_VOLT 13u
#define DXL_ADDR_MAX_TORQUE 14u
#define DXL_ADDR_STATUS_RETURN 16u
#define DXL_ADDR_ALARM_LED 17u
#define DXL_ADDR_SHUTDOWN 18u
#define DXL_ADDR_TORQUE_ENABLE 24u
#define DXL_ADDR_LED 25u
#define DXL_ADDR_GOAL_POSITION 30u
#define DXL_ADDR_MOVING_SPEED 32u
#define DXL_ADDR_TORQUE_LIMIT 34u
#define DXL_ADDR_PRESENT_POSITION 36u
#define DXL_ADDR_PRESENT_SPEED 38u
#define DXL_ADDR_PRESENT_LOAD 40u
#define DXL_ADDR_PRESENT_VOLTAGE 42u
#define DXL_ADDR_PRESENT_TEMP 43u
#define DXL_ADDR_REGISTERED 44u
#define DXL_ADDR_MOVING 46u
#define DXL_ADDR_LOCK 47u
#define DXL_ADDR_PUNCH 48u
#define DXL_TABLE_BYTES 50u         /* addresses 0..49 */

/* Checksum over n bytes starting at ID (i.e. packet + 2). */
uint8_t dxl_checksum(const uint8_t *from_id, uint8_t n);

/* Generic packet: id, instruction and n parameter bytes. */
uint8_t dxl_build(uint8_t *out, uint8_t cap, uint8_t id, uint8_t inst,
                  const uint8_t *params, uint8_t n);

uint8_t dxl_build_ping(uint8_t *out, uint8_t cap, uint8_t id);
/* READ n bytes from addr; n >= 1 and addr + n within the control table. */
uint8_t dxl_build_read(uint8_t *out, uint8_t cap, uint8_t id, uint8_t addr, uint8_t n);
/* WRITE / REG_WRITE n >= 1 data bytes at addr. */
uint8_t dxl_build_write(uint8_t *out, uint8_t cap, uint8_t id, uint8_t addr,
                        const uint8_t *data, uint8_t n);
uint8_t dxl_build_reg_write(uint8_t *out, uint8_t cap, uint8_t id, uint8_t addr,
                            const uint8_t *data, uint8_t n);
uint8_t dxl_build_action(uint8_t *out, uint8_t cap, uint8_t id);
uint8_t dxl_build_reset(uint8_t *out, uint8_t cap, uint8_t id);

/* SYNC_WRITE (always to the broadcast ID) of data_len bytes at addr to
 * count servos: data holds count * data_len bytes, servo i's at
 * data + i * data_len. LEN = (data_len + 1) * count + 4. */
uint8_t dxl_build_sync_write(uint8_t *out, uint8_t cap, uint8_t addr, uint8_t data_len,
                             const uint8_t *ids, const uint8_t *data, uint8_t count);

/* SYNC_WRITE of goal positions (address 30) to count servos, and moving
 * speeds (address 32) as well when speed is not NULL. Values go little
 * endian; goal ticks above 1023 or speeds above 1023 are refused (returns 0).
 * 18 servos: 62 bytes without speeds, 98 with. */
uint8_t dxl_build_sync_goal(uint8_t *out, uint8_t cap, const uint8_t *ids,
                            const uint16_t *goal_ticks, const uint16_t *speed, uint8_t count);

/* Wire size of a sync write of data_len bytes to count servos. */
#define DXL_SYNC_WRITE_BYTES(data_len, count) \
    ((uint16_t)(DXL_OVERHEAD_BYTES + 2u + ((data_len) + 1u) * (count)))

#ifdef __cplusplus
}
#endif
#endif /* DXL_PACKET_H */
