"""`hexapod simulate` and `hexapod compare` on the gait reference."""

import json
from dataclasses import replace

import numpy as np
import pytest

from hexapod import cli, daq, gait, robot, simulate


@pytest.fixture(scope="module")
def rb():
    return robot.load()


@pytest.fixture(scope="module")
def tripod(rb):
    params = replace(simulate.GaitParams.from_robot(rb), cycles=2)
    return params, simulate.run(rb, params)


def test_tripod_walk_forces_follow_the_support_pattern(rb, tripod):
    params, a = tripod
    Mg = rb.total_mass_kg * rb.raw["robot"]["gravity_mps2"]
    assert not np.all(a.support)                           # legs do swing
    assert np.all(a.min_norm_N[~a.support] == 0.0)         # no force on a swing foot
    np.testing.assert_allclose(a.min_norm_N[..., 2].sum(axis=1), Mg, rtol=1e-9)
    # horizontal forces accelerate the body: zero while walking steadily
    np.testing.assert_allclose(a.min_norm_N[..., 0].sum(axis=1), a.wrench[:, 0], atol=1e-9)
    tripod_135 = np.all(a.support == np.array([1, 0, 1, 0, 1, 0], bool), axis=1)
    assert tripod_135.sum() > 10
    # leg 5 (RM) alone on the right balances LF and LR about the x axis (lever rule)
    y = a.feet_body_m[tripod_135][..., 1]
    y_left = (y[:, 0] + y[:, 2]) / 2
    np.testing.assert_allclose(a.min_norm_N[tripod_135, 4, 2], Mg * y_left / (y_left - y[:, 4]), rtol=0.02)
    assert np.all(a.margin_m > 0)


def test_margin_agrees_with_the_gait_engine(rb, tripod):
    _, a = tripod
    theirs_mm = gait.support_margin(a.feet_body_m[..., :2] * 1000.0, a.support)
    np.testing.assert_allclose(a.margin_m * 1000.0, theirs_mm, atol=1e-6)


def test_higher_sample_rate_resamples_the_same_walk(rb):
    top_hz = rb.raw["gait"]["max_frame_rate_hz"]
    p = replace(simulate.GaitParams.from_robot(rb), cycles=1, rate_hz=float(top_hz))
    frames = simulate.gait_samples(rb, p)
    fine = simulate.gait_samples(rb, replace(p, rate_hz=5.0 * top_hz))
    assert frames["frame_hz"] == fine["frame_hz"] == top_hz
    assert np.diff(fine["t_s"]) == pytest.approx(1.0 / (5.0 * top_hz))
    # the gait's own frames are every fifth sample; between them, straight lines
    for key in ("q_rad", "qd_rad_s", "qdd_rad_s2", "support"):
        np.testing.assert_allclose(fine[key][::5], frames[key][:len(fine[key][::5])], atol=1e-12)
    mid = 0.4 * frames["q_rad"][10] + 0.6 * frames["q_rad"][11]
    np.testing.assert_allclose(fine["q_rad"][53], mid, atol=1e-12)


def test_steady_cycle_is_one_period_with_both_tripods(rb):
    params = simulate.GaitParams.from_robot(rb)
    cyc = simulate.steady_cycle(rb, params)
    assert len(cyc.t_s) == round(params.period_s * params.rate_hz)
    sets = {s for _, s in cyc.transitions()}
    assert frozenset({1, 3, 5}) in sets and frozenset({2, 4, 6}) in sets


def test_simulate_cli_writes_csv_and_figures(tmp_path, capsys):
    out, figs = tmp_path / "sim.csv", tmp_path / "figs"
    assert cli.main(["simulate", "--gait", "tripod", "--cycles", "1", "--out", str(out), "--plot", str(figs)]) == 0
    text = capsys.readouterr().out
    assert "stability margin" in text and "min-norm (eq 20)" in text
    header = [l for l in out.read_text().splitlines() if not l.startswith("#")][0].split(",")
    for col in ("t_s", "leg1_femur_tau_Nm", "leg6_fz_N", "leg3_support", "stability_margin_mm", "leg2_tibia_dps2"):
        assert col in header
    for stem in ("foot_forces", "joint_torques", "foot_trajectories"):
        assert (figs / f"{stem}.png").stat().st_size > 0 and (figs / f"{stem}.svg").stat().st_size > 0


def test_simulate_cli_refuses_bad_parameters(capsys):
    assert cli.main(["simulate", "--period-s", "-1"]) == 2
    assert "period_s must be positive" in capsys.readouterr().err
    assert cli.main(["simulate", "--height-mm", "400"]) == 2
    assert "error:" in capsys.readouterr().err


def _capture_from(cycle, tmp_path, offset, rate=200.0, duration=10.0, noise=0.3):
    rng = np.random.default_rng(1)
    t = np.arange(0.0, duration, 1 / rate)
    sim = cycle.at(t, offset)
    out = tmp_path / "walk.csv"
    with open(out, "w") as f:
        f.write("host_t_s,sample,LF_N,ch2_N\n")
        np.savetxt(f, np.column_stack((t, np.arange(len(t)), sim[:, 0] + rng.normal(0, noise, len(t)),
                                       sim[:, 4] + rng.normal(0, noise, len(t)))), delimiter=",", fmt="%.6f")
    meta, ev = daq.sidecar_paths(out)
    meta.write_text(json.dumps({"gait": {"gait": "tripod", "walks": [
        {"length_mm": 50.0, "height_mm": 30.0, "period_s": cycle.period_s}]}}))
    rows = ["host_t_s,event,step,support,fw_t_ms,text"]
    step = 0
    for c in range(int(duration / cycle.period_s)):
        for tt, legs in cycle.transitions():
            te = offset + c * cycle.period_s + tt
            if 0.5 < te < duration - 0.5:
                sup = "".join(map(str, sorted(legs)))
                rows.append(f"{te:.6f},phase,{step},{sup},{int(te * 1000)},\"# phase\"")
                step += 1
    ev.write_text("\n".join(rows) + "\n")
    return out


def test_compare_cli_against_a_capture_of_the_simulated_walk(rb, tmp_path, capsys):
    cycle = simulate.steady_cycle(rb, simulate.GaitParams.from_robot(rb))
    path = _capture_from(cycle, tmp_path, offset=0.7)
    figs = tmp_path / "cmp"
    assert cli.main(["compare", str(path), "--map", "ch2=RM", "--json", "--plot", str(figs)]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["method"] == "events"
    assert {l["name"] for l in res["legs"]} == {"LF", "RM"}
    for leg in res["legs"]:
        assert leg["rmse_N"] == pytest.approx(0.3, abs=0.1)
        assert leg["correlation"] > 0.95
        assert abs(leg["timing_offset_s"]) <= 2 * cycle.dt_s
    assert (figs / "compare_leg1.png").exists() and (figs / "compare_leg5.svg").exists()
    assert cli.main(["compare", str(path), "--map", "ch2=RM", "--align", "xcorr"]) == 0
    text = capsys.readouterr().out
    assert "aligned by xcorr" in text and "5 RM" in text


def test_compare_cli_reports_a_bad_capture(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("host_t_s,sample,ch1_N\n0,0,1\n0.1,1,2\n")
    assert cli.main(["compare", str(bad)]) == 2
    assert "map them" in capsys.readouterr().err
    assert cli.main(["compare", str(bad), "--map", "ch1"]) == 2
    assert "CHANNEL=LEG" in capsys.readouterr().err


def test_compare_uses_the_recorded_gait_period(rb, tmp_path, capsys):
    slow = simulate.steady_cycle(rb, simulate.GaitParams.from_robot(rb, period_s=3.0))
    path = _capture_from(slow, tmp_path, offset=0.4, duration=15.0)
    assert cli.main(["compare", str(path), "--map", "ch2=RM", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert "period 3 s" in res["gait"]
    assert all(l["correlation"] > 0.95 for l in res["legs"])
