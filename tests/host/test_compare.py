"""Measured against simulated: alignment by events and by cross-correlation, metrics."""

import json

import numpy as np
import pytest

from hexapod import compare, daq, robot

PERIOD = 2.0


def _tripod_cycle(n=400):
    """A synthetic tripod cycle: half-sine loads on the support legs."""
    t = np.arange(n) * PERIOD / n
    first = t < PERIOD / 2
    support = np.zeros((n, 6), bool)
    support[:, [0, 2, 4]] = first[:, None]
    support[:, [1, 3, 5]] = ~first[:, None]
    ph = np.mod(t, PERIOD / 2) / (PERIOD / 2)
    load = 6.0 + 2.0 * np.sin(2 * np.pi * ph) + 1.5 * np.sin(4 * np.pi * ph)
    fz = np.where(support, load[:, None], 0.0)
    fz[:, 0] *= 1.1          # the front leg carries a little more: breaks the symmetry
    return compare.Cycle(t, fz, support, PERIOD)


def _write_capture(tmp_path, cycle, offset, *, lag=0.0, noise=0.2, events=True, names=("LF", "ch2"),
                   legs=(0, 3), rate=500.0, duration=12.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / rate) + 0.0137
    sim = cycle.at(t - lag, offset)
    cols = {"host_t_s": t, "sample": np.arange(len(t))}
    for name, leg in zip(names, legs):
        cols[f"{name}_N"] = sim[:, leg] + rng.normal(0, noise, len(t))
    out = tmp_path / "run.csv"
    with open(out, "w") as f:
        f.write(",".join(cols) + "\n")
        np.savetxt(f, np.column_stack(list(cols.values())), delimiter=",", fmt="%.6f")
    meta_p, ev_p = daq.sidecar_paths(out)
    meta_p.write_text(json.dumps({"schema": daq.SCHEMA, "gait": {"gait": "tripod"}}))
    with open(ev_p, "w") as f:
        f.write("host_t_s,event,step,support,fw_t_ms,text\n")
        if events:
            trans = cycle.transitions()
            k = 0
            for c in range(int(duration / PERIOD) + 1):
                for tt, legs_set in trans:
                    te = offset + c * PERIOD + tt + rng.normal(0, 0.002)
                    if 1.0 < te < duration - 1.0:
                        sup = "".join(str(x) for x in sorted(legs_set))
                        f.write(f"{te:.6f},phase,{k},{sup},{int(te * 1000)},\"# phase step={k} support={sup}\"\n")
                        k += 1
            f.write("5.0,status,,,,\"# status ok\"\n")
    return out


@pytest.fixture(scope="module")
def rb():
    return robot.load()


@pytest.mark.parametrize("offset", [0.3, 1.37])
def test_events_align_the_simulation(tmp_path, rb, offset):
    cycle = _tripod_cycle()
    path = _write_capture(tmp_path, cycle, offset)
    meas = compare.load_measured(path, rb, {"ch2": "RR"})
    assert sorted(meas.forces_N) == [0, 3]
    assert len(meas.events) > 5
    res = compare.compare(meas, cycle)
    assert res.method == "events"
    assert abs(np.angle(np.exp(2j * np.pi * (res.offset_s - offset) / PERIOD))) * PERIOD / (2 * np.pi) < 0.01
    for r in res.legs:
        assert r.rmse_N == pytest.approx(0.2, abs=0.05)       # the noise added
        assert r.correlation > 0.95
        assert abs(r.timing_offset_s) < 0.01
    assert res.window_s[0] > 1.0 and res.window_s[1] < 11.0


def test_cross_correlation_aligns_without_events(tmp_path, rb):
    cycle = _tripod_cycle()
    path = _write_capture(tmp_path, cycle, 0.81, events=False)
    res = compare.compare(compare.load_measured(path, rb, {"ch2": "4"}), cycle)
    assert res.method == "xcorr"
    assert res.offset_s == pytest.approx(0.81, abs=2 * cycle.dt_s)
    assert all(r.correlation > 0.95 for r in res.legs)


def test_a_delayed_measurement_shows_its_timing_offset(tmp_path, rb):
    cycle = _tripod_cycle()
    path = _write_capture(tmp_path, cycle, 0.5, lag=0.08, noise=0.05)
    res = compare.compare(compare.load_measured(path, rb, {"ch2": "RR"}), cycle, method="events")
    for r in res.legs:
        assert r.timing_offset_s == pytest.approx(0.08, abs=2 * cycle.dt_s)
        # a lag costs: the rmse is well above the noise
        assert r.rmse_N > 0.3


def test_peak_error_is_measured_minus_simulated(tmp_path, rb):
    cycle = _tripod_cycle()
    path = _write_capture(tmp_path, cycle, 0.2, noise=0.0)
    cols, _ = daq.read_capture(path)
    scaled = cycle.fz_N.copy()
    scaled[:, 0] *= 0.8              # the model overestimates leg 1 by 25 %
    weaker = compare.Cycle(cycle.t_s, scaled, cycle.support, PERIOD)
    res = compare.compare(compare.load_measured(path, rb, {"ch2": "RR"}), weaker)
    r0 = next(r for r in res.legs if r.leg == 0)
    assert r0.peak_error_N == pytest.approx(0.2 * cycle.fz_N[:, 0].max(), rel=0.05)
    assert r0.correlation > 0.99


def test_report_lists_every_measured_leg(tmp_path, rb):
    cycle = _tripod_cycle()
    res = compare.compare(compare.load_measured(_write_capture(tmp_path, cycle, 0.3), rb, {"ch2": "RR"}), cycle)
    text = compare.report(res, rb)
    assert "aligned by events" in text
    assert "1 LF" in text and "4 RR" in text and "ch2" in text


def test_channel_names_map_to_legs(rb):
    assert compare.leg_for_channel("LF_N", rb) == 0
    assert compare.leg_for_channel("rm", rb) == 4
    assert compare.leg_for_channel("leg3", rb) == 2
    assert compare.leg_for_channel("F6", rb) == 5
    assert compare.leg_for_channel("ch1", rb) is None
    assert compare.leg_for_channel("leg7", rb) is None


def test_bad_captures_are_refused(tmp_path, rb):
    cycle = _tripod_cycle()
    path = _write_capture(tmp_path, cycle, 0.3, names=("ch1", "ch2"))
    with pytest.raises(ValueError, match="no force channel names a leg"):
        compare.load_measured(path, rb)
    with pytest.raises(ValueError, match="unknown leg"):
        compare.load_measured(path, rb, {"ch1": "XX"})
    with pytest.raises(ValueError, match="no channel"):
        compare.load_measured(path, rb, {"ch9": "LF"})
    with pytest.raises(ValueError, match="both measure"):
        compare.load_measured(path, rb, {"ch1": "LF", "ch2": "1"})
    with pytest.raises(ValueError, match="alignment method"):
        compare.compare(compare.load_measured(path, rb, {"ch1": "LF"}), cycle, method="magic")
    bad = tmp_path / "bad.csv"
    bad.write_text("time,LF_N\n0,1\n1,2\n")
    with pytest.raises(ValueError, match="host_t_s"):
        compare.load_measured(bad, rb)


def test_events_of_a_set_seen_twice_a_cycle_do_not_fool_the_alignment():
    """All six feet are down twice a cycle; the first event may be one of those."""
    base = _tripod_cycle()
    sup = base.support.copy()
    n = len(sup)
    for k in (0, n // 2):
        sup[k:k + 4] = True            # both tripods down for a moment
    cycle = compare.Cycle(base.t_s, base.fz_N, sup, PERIOD)
    trans = cycle.transitions()
    six = [tt for tt, s in trans if len(s) == 6]
    assert len(six) == 2
    offset = 0.61
    # the second all-down moment of the cycle comes first, then the rest
    events = [(offset + six[1], frozenset(range(1, 7)))]
    events += [(offset + PERIOD + tt, s) for tt, s in trans]
    got = compare.offset_from_events(events, cycle)
    assert got == pytest.approx(offset, abs=1e-9)
