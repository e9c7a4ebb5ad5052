#!/usr/bin/env python3
"""Cycles per function from a `simrun --profile` dump.

Usage: bench/profile.py prog.elf profile.txt [--top N]
Maps each address to the function symbol below it (avr-nm -n).
"""
import argparse
import bisect
import subprocess
import sys


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("elf")
    ap.add_argument("profile")
    ap.add_argument("--top", type=int, default=25)
    a = ap.parse_args()
    nm = subprocess.run(["avr-nm", "-n", a.elf], capture_output=True, text=True, check=True).stdout
    syms = []
    for line in nm.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1] in "tTwW":
            syms.append((int(parts[0], 16), parts[2]))
    addrs = [s[0] for s in syms]
    totals: dict[str, int] = {}
    with open(a.profile) as f:
        for line in f:
            pc_s, cyc_s = line.split()
            i = bisect.bisect_right(addrs, int(pc_s, 16)) - 1
            name = syms[i][1] if i >= 0 else "?"
            totals[name] = totals.get(name, 0) + int(cyc_s)
    total = sum(totals.values()) or 1
    for name, cyc in sorted(totals.items(), key=lambda kv: -kv[1])[: a.top]:
        print(f"{cyc:12d} {100.0 * cyc / total:5.1f}%  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
