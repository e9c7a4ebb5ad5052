#!/usr/bin/env bash
# Runs every bench/*.sh in name order. Each prints `bench <name> <key>=<N> ...`
# lines; a failing bench fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
for b in bench/*.sh; do
  [ -e "$b" ] || continue
  bash "$b" || { echo "bench script failed: $b" >&2; status=1; }
done
exit $status
