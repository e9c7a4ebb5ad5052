#!/usr/bin/env python3
"""Fail the build when the firmware ELF exceeds its flash or static-RAM budget.

Reads section sizes with avr-size (SysV format): flash = .text + .data,
static RAM = .data + .bss. Prints one line, `size flash=N/MAX ram=N/MAX`.
"""
import argparse
import subprocess
import sys


def sections(elf: str) -> dict[str, int]:
    out = subprocess.run(["avr-size", "-A", elf], check=True, capture_output=True, text=True).stdout
    sizes = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("elf")
    ap.add_argument("--flash-max", type=int, required=True)
    ap.add_argument("--ram-max", type=int, required=True)
    a = ap.parse_args()
    s = sections(a.elf)
    flash = s.get(".text", 0) + s.get(".data", 0)
    ram = s.get(".data", 0) + s.get(".bss", 0) + s.get(".noinit", 0)
    print(f"size flash={flash}/{a.flash_max} ram={ram}/{a.ram_max}")
    bad = []
    if flash > a.flash_max:
        bad.append(f"flash {flash} > {a.flash_max} bytes")
    if ram > a.ram_max:
        bad.append(f"static RAM {ram} > {a.ram_max} bytes")
    if bad:
        print("error: firmware over budget: " + "; ".join(bad), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
