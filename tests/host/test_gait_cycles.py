"""What `cycles` of a walk means for the distance covered (shared/protocol.md):
the body travels as far as that many cycles at full speed, the speed ramps
included (tripod and wave exactly; ripple up to a sixth of a cycle more,
because its stop waits for the legs in the air)."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod import gait as gait_mod
from hexapod import robot as robot_mod


@pytest.mark.parametrize("gait,extra_cycles", [("tripod", 0.0), ("wave", 0.0), ("ripple", 1 / 6)])
@pytest.mark.parametrize("cycles", [1, 2, 4])
def test_walk_of_n_cycles_covers_n_full_speed_cycles(gait, extra_cycles, cycles):
    rb = robot_mod.load()
    p = gait_mod.GaitParams.defaults(rb, gait=gait)
    t = gait_mod.timing(p, rb)
    w = gait_mod.walk(p, stop_at_frame=cycles * t.cycle_frames + 1, rb=rb)
    assert w.stopped_frame is not None
    duty = t.support_frames / t.cycle_frames
    per_cycle_mm = p.step_length_mm / duty  # support feet travel one step length per support phase
    distance = float(np.hypot(*w.body_xy_mm[-1]))
    assert cycles * per_cycle_mm - 1e-6 <= distance <= (cycles + extra_cycles) * per_cycle_mm + 1e-6
