#!/usr/bin/env bash
# Bounded libFuzzer runs (`make fuzz`) of the two packet parsers:
#   dxl_parser  the driver's status parser (firmware/core/dxl_parser.c)
#   vax12       the virtual AX-12's instruction parser (emulator/vax12.c)
#   dxl_txn     driver transactions (firmware/core/dxl.c) hearing any bytes
# Built with Debian's clang, -fsanitize=fuzzer,address,undefined, into
# $BUILD/fuzz. Each runs FUZZ_SECONDS (default 25) from its seed corpus in
# tests/fuzz/corpus/<target> (new inputs go to $BUILD/fuzz/corpus/<target>,
# not into the tree). A crash leaves its input in $BUILD/fuzz/artifacts and
# fails the run: copy that file into tests/fuzz/regressions/<target>/, where
# the native test FuzzRegressions replays it for ever after.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BUILD="${HEXAPOD_BUILD:-$ROOT/build}"
OUT="$BUILD/fuzz"
SECONDS_EACH="${FUZZ_SECONDS:-25}"
CC="${FUZZ_CC:-clang}"
mkdir -p "$OUT/artifacts"
FLAGS=(-g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -Wall -Wextra -Werror -I"$ROOT/firmware/core" -I"$ROOT/emulator" -I"$ROOT/tests/fuzz")

"$CC" "${FLAGS[@]}" -o "$OUT/fuzz_dxl_parser" "$ROOT/tests/fuzz/fuzz_dxl_parser.c" "$ROOT/firmware/core/dxl_parser.c"
"$CC" "${FLAGS[@]}" -o "$OUT/fuzz_vax12" "$ROOT/tests/fuzz/fuzz_vax12.c" "$ROOT/emulator/vax12.c" -lm
# The driver needs robot_config.h (the robot's servo IDs) and the PC bus HAL.
mkdir -p "$OUT/generated"
PY="$ROOT/.venv/bin/python"; [ -x "$PY" ] || PY=python3
PYTHONPATH="$ROOT/host" "$PY" -m hexapod.codegen --robot "$ROOT/shared/robot.toml" "$OUT/generated/robot_config.h"
"$CC" "${FLAGS[@]}" -I"$OUT/generated" -I"$ROOT/firmware/hal" -I"$ROOT/firmware/native" \
  -o "$OUT/fuzz_dxl_txn" "$ROOT/tests/fuzz/fuzz_dxl_txn.c" "$ROOT/firmware/core/dxl.c" \
  "$ROOT/firmware/core/dxl_packet.c" "$ROOT/firmware/core/dxl_parser.c" "$ROOT/firmware/core/fmt.c" \
  "$ROOT/firmware/native/hal_bus_native.c" "$ROOT/firmware/native/hal_native_time.c" \
  "$ROOT/emulator/vbus.c" "$ROOT/emulator/vax12.c" -lm

status=0
for t in dxl_parser vax12 dxl_txn; do
  mkdir -p "$OUT/corpus/$t"
  dirs=("$OUT/corpus/$t")
  for d in "$ROOT/tests/fuzz/corpus/$t" "$ROOT/tests/fuzz/regressions/$t"; do
    [ -d "$d" ] && dirs+=("$d")
  done
  echo "fuzz $t: ${SECONDS_EACH}s"
  if ! "$OUT/fuzz_$t" -max_total_time="$SECONDS_EACH" -max_len=600 -print_final_stats=1 \
        -artifact_prefix="$OUT/artifacts/${t}-" "${dirs[@]}" 2>"$OUT/$t.log"; then
    echo "fuzz $t: FAILED, see $OUT/$t.log and $OUT/artifacts/" >&2
    tail -n 30 "$OUT/$t.log" >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$OUT/$t.log" | sed "s/^/fuzz $t: /"
  fi
done
exit $status
