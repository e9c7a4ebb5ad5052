#!/usr/bin/env bash
# Kinematics on the ATmega644P at 16 MHz, in simavr (issue 3): exact cycle
# counts of the fixed-point primitives, the leg IK/FK, the whole six-leg frame
# and the avr-libc float IK baseline. Needs `make firmware native` (done by
# `make bench`). Prints only `bench <name> <key>=<N>` lines.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${HEXAPOD_BUILD:-$PWD/build}"
SIMRUN="$BUILD/native/bench/simrun"
if [ ! -x "$SIMRUN" ]; then
  echo "10_kinematics: $SIMRUN missing (libsimavr not found at configure time?)" >&2
  exit 1
fi
for prog in fixmath kin; do
  elf="$BUILD/avr/bench/bench_$prog.elf"
  if [ ! -f "$elf" ]; then
    echo "10_kinematics: $elf missing: run make firmware" >&2
    exit 1
  fi
  "$SIMRUN" --max-cycles 200000000 "$elf"
done
