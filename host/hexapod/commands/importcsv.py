"""``hexapod import FILE.csv``: a lab DAQ export into the capture CSV schema."""

from __future__ import annotations

import sys
from pathlib import Path

from .. import daq, importer


def register(sub) -> None:
    p = sub.add_parser("import", help="convert a CSV exported by lab DAQ software into the capture schema")
    p.add_argument("file", help="the exported CSV/TXT")
    p.add_argument("--out", default=None, help="output CSV (default <file>.hexapod.csv next to it)")
    p.add_argument("--delimiter", default=None, help="field separator (default: detected; 'tab', 'space')")
    p.add_argument("--decimal", default=None, choices=(".", ","), help="decimal mark (default: detected)")
    p.add_argument("--rate", type=float, default=None, help="sample rate, Hz, when the file has no time column")
    p.add_argument("--cal", default=None, help="calibration TOML ([channel] gain, offset) for non-force units")
    p.set_defaults(func=run)


def run(args) -> int:
    src = Path(args.file)
    out = Path(args.out) if args.out else src.with_name(src.stem + ".hexapod.csv")
    if out.resolve() == src.resolve():
        print("error: --out would overwrite the input", file=sys.stderr)
        return 2
    delim = {"tab": "\t", "space": " "}.get(args.delimiter or "", args.delimiter)
    try:
        cal = daq.load_calibration(args.cal) if args.cal else None
        imp = importer.read_export(src, delimiter=delim, decimal=args.decimal, rate_hz=args.rate,
                                   calibration=cal)
        csv_p, meta_p = importer.write_capture(imp, out, src)
    except OSError as exc:
        print(f"error: {src}: {exc.strerror}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    lay = imp.layout
    shown = {"\t": "tab", " ": "space"}.get(lay.delimiter, lay.delimiter)
    print(f"{src}: {len(lay.header_lines)} header line(s), delimiter '{shown}', decimal '{lay.decimal}', "
          f"{len(imp.host_t_s)} rows, channels {', '.join(c.name for c in imp.channels)}")
    for n in imp.notes:
        print(f"note: {n}")
    print(f"wrote {csv_p} and {meta_p.name}")
    return 0
