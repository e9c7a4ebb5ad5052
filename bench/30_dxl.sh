#!/usr/bin/env bash
# The Dynamixel per-frame SYNC_WRITE on the ATmega644P in simavr (bench/avr_dxl.c):
#   bench dxl_sync_write18 bytes=62 wire_us=620 cycles=N max_cycles=N isr_cycles=N sim_us=N
#     18 goal positions: packet bytes and their time on a 1 Mbps wire (limit
#     62 bytes, 620 us), CPU cycles of building and starting the send (the
#     control frame's cost), interrupt cycles while the bytes go out, and
#     call-to-transmit-complete as simavr runs it (it counts 11 bits a byte
#     and has no transmit double buffer, so it is longer than the wire);
#   bench dxl_sync_write18_speed ...  the same with moving speeds (98 bytes);
#   bench dxl_startup18 / dxl_ping / dxl_health_read / dxl_scan254 /
#     dxl_ping_missing us=N  bus time of those transactions (PC wire model).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${HEXAPOD_BUILD:-$PWD/build}
"$BUILD/native/bench/simrun" --max-cycles 200000000 "$BUILD/avr/bench/bench_dxl.elf"
# Bus time of start-up, ping, health read, scan and a missing servo on the
# PC model of the wire (bench/dxl_times.py; 10 us a byte, return delay 0).
"$PWD/.venv/bin/python" bench/dxl_times.py
