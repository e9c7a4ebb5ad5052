#!/usr/bin/env bash
# The main job (`make demo`) end to end on the emulated robot in real time
# (issue 9: "well under two minutes"):
#   bench demo wall_ms=N control_frames=N phase_events=N commands=N errors=N
#     wall_ms: the whole `hexapod demo` run (emulator start, 3 tripod cycles,
#       stop, model, CSVs and figures, emulator stop); control_frames: the
#       SYNC_WRITEs the firmware sent meanwhile (from the bus log).
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
start=$(date +%s%N)
.venv/bin/hexapod demo --out "$out/demo" > "$out/log" 2>&1 || { cat "$out/log" >&2; exit 1; }
end=$(date +%s%N)
.venv/bin/python - "$out/demo/summary.json" $(( (end - start) / 1000000 )) <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"bench demo wall_ms={sys.argv[2]} control_frames={s['control_frames']} "
      f"phase_events={s['phase_events']} commands={s['commands_sent']} errors={len(s['errors'])}")
PY
