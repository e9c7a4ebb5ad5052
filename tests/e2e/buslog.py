"""Reading the emulator's bus log (one packet a line: time_us, tx|rx, hex bytes)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hexapod import robot as robot_mod


@dataclass
class Packet:
    t_us: int
    direction: str
    data: bytes

    @property
    def is_sync_write(self) -> bool:
        return self.direction == "tx" and len(self.data) > 7 and self.data[2] == 0xFE and self.data[4] == 0x83


def read(path: Path) -> list[Packet]:
    out = []
    text = Path(path).read_text()
    lines = text.splitlines()
    if text and not text.endswith("\n"):
        lines = lines[:-1]  # the emulator is still writing this one
    for line in lines:
        words = line.split()
        if len(words) < 3:
            continue
        out.append(Packet(int(words[0]), words[1], bytes(int(w, 16) for w in words[2:])))
    return out


def sync_goals(packets: list[Packet], ids: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """(times_us[n], ticks[n, len(ids)]) of every goal-position SYNC_WRITE, columns in `ids` order."""
    times, rows = [], []
    col = {sid: i for i, sid in enumerate(ids)}
    for p in packets:
        if not p.is_sync_write or p.data[5] != 30 or len(p.data) != p.data[3] + 4:
            continue
        step = p.data[6] + 1
        body = p.data[7:-1]
        row = np.full(len(ids), -1, dtype=int)
        for k in range(0, len(body) - step + 1, step):
            sid = body[k]
            if sid in col:
                row[col[sid]] = body[k + 1] | (body[k + 2] << 8)
        if (row < 0).any():
            continue  # not a full-robot goal frame
        times.append(p.t_us)
        rows.append(row)
    return np.array(times, dtype=np.int64), np.array(rows, dtype=int).reshape(-1, len(ids))


def robot_ids(rb=None) -> list[int]:
    rb = rb or robot_mod.load()
    return [sid for leg in rb.legs for sid in leg.ids]


def tick_windows(rb=None) -> tuple[np.ndarray, np.ndarray]:
    """Joint-limit window of every servo in ticks (robot-description order)."""
    rb = rb or robot_mod.load()
    j, s = rb.raw["joints"], rb.raw["servo"]
    lo, hi = [], []
    for leg in rb.legs:
        for k, name in enumerate(robot_mod.JOINTS):
            ends = [s["centre_ticks"] + leg.dirs[k] * (j[f"{name}_{e}_deg"] - j[f"{name}_angle_at_centre_deg"])
                    / rb.deg_per_tick + leg.trim_ticks[k] for e in ("min", "max")]
            lo.append(max(s["min_ticks"], int(np.floor(min(ends) + 0.5))))
            hi.append(min(s["max_ticks"], int(np.floor(max(ends) + 0.5))))
    return np.array(lo), np.array(hi)
