#!/usr/bin/env bash
# The gait engine on the ATmega644P in simavr (bench/avr_gait.c):
#   bench gait_frame cycles=N max_cycles=N frames=N
#     one full control frame (gait for six legs + body transform + IK + ticks),
#     mean and worst over two steady cycles of the default walk; target
#     cycles <= 24000 (1.5 ms at 16 MHz, room for a 200 Hz loop);
#   bench gait_frame_start ...  the first cycle from standing (speed ramp);
#   bench gait_frame_<type>_turn ...  the same for each gait, heading and turn;
#   bench gait_part_<piece> cycles=N  the pieces a frame is made of;
#   bench gait_check_piece_max / gait_start_piece_max cycles=N  the longest
#     single piece of the check and the start run between frames.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${HEXAPOD_BUILD:-$PWD/build}
"$BUILD/native/bench/simrun" --max-cycles 2000000000 "$BUILD/avr/bench/bench_gait.elf"
