"""Swing quintics (hexapod.trajectory): the closed forms solve the twelve
conditions, pass through the three points and match the support's rates."""

import numpy as np
import pytest

from hexapod import trajectory as tr

RNG = np.random.default_rng(4)
CASES = [tuple(RNG.uniform(-60, 60, 5)) for _ in range(25)]


@pytest.mark.parametrize("a0, am, a1, v0, v1", CASES)
def test_closed_form_is_the_solution_of_the_twelve_conditions(a0, am, a1, v0, v1):
    c1, c2 = tr.solve_coefficients(a0, am, a1, v0, v1)
    s = np.linspace(0, 1, 401)
    ref = np.where(s <= 0.5, np.polyval(c1[::-1], s), np.polyval(c2[::-1], s))
    assert np.allclose(tr.swing(s, a0, am, a1, v0, v1), ref, atol=1e-9)


@pytest.mark.parametrize("a0, am, a1, v0, v1", CASES[:8])
def test_boundary_conditions_are_exact(a0, am, a1, v0, v1):
    sw = lambda s, order=0: float(tr.swing(s, a0, am, a1, v0, v1, order))
    assert sw(0.0) == pytest.approx(a0, abs=1e-12)
    assert sw(0.5) == pytest.approx(am, abs=1e-12)
    assert sw(1.0) == pytest.approx(a1, abs=1e-12)
    assert sw(0.0, 1) == pytest.approx(v0, abs=1e-12)
    assert sw(1.0, 1) == pytest.approx(v1, abs=1e-12)
    assert sw(0.0, 2) == pytest.approx(0.0, abs=1e-12)
    assert sw(1.0, 2) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("order", [0, 1, 2, 3, 4])
def test_halves_meet_at_the_apex_up_to_the_fourth_derivative(order):
    a0, am, a1, v0, v1 = CASES[0]
    eps = 1e-7
    left = tr.swing(0.5 - eps, a0, am, a1, v0, v1, order)
    right = tr.swing(0.5 + eps, a0, am, a1, v0, v1, order)
    scale = max(1.0, abs(float(left)))
    assert abs(float(left - right)) / scale < 1e-4


def test_derivatives_are_those_of_the_angle():
    a0, am, a1, v0, v1 = CASES[3]
    s = np.linspace(0.01, 0.99, 300)
    h = 1e-6
    for order in (1, 2):
        num = (tr.swing(s + h, a0, am, a1, v0, v1, order - 1) - tr.swing(s - h, a0, am, a1, v0, v1, order - 1)) / (2 * h)
        assert np.allclose(tr.swing(s, a0, am, a1, v0, v1, order), num, rtol=1e-5, atol=1e-4)


def test_zero_rates_at_the_ends_would_jerk_the_leg():
    # The paper's rest-to-rest ends against ours: with the support's rate the
    # joint keeps its velocity through lift-off; zero rates stop it dead.
    a0, am, a1 = 0.0, 20.0, 10.0
    support_rate = -10.0
    ours = tr.swing(0.0, a0, am, a1, support_rate, support_rate, 1)
    paper = tr.swing(0.0, a0, am, a1, 0.0, 0.0, 1)
    assert float(ours) == pytest.approx(support_rate)
    assert abs(float(paper) - support_rate) == pytest.approx(10.0)


def test_vectorised_over_joints_and_times():
    s = np.linspace(0, 1, 11)[:, None]
    a0, am, a1 = np.array([0.0, 30.0, 120.0]), np.array([5.0, 50.0, 135.0]), np.array([10.0, 30.0, 120.0])
    out = tr.swing(s, a0, am, a1, np.zeros(3), np.zeros(3))
    assert out.shape == (11, 3)
    assert np.allclose(out[0], a0) and np.allclose(out[5], am) and np.allclose(out[-1], a1)


def test_smoothstep_rest_to_rest():
    u = np.linspace(0, 1, 101)
    y = tr.smoothstep(u)
    assert y[0] == 0 and y[-1] == pytest.approx(1)
    assert np.all(np.diff(y) >= 0)
    assert tr.smoothstep(np.array([0.0, 1.0]), 1) == pytest.approx([0, 0])
    assert tr.smoothstep(np.array([0.0, 1.0]), 2) == pytest.approx([0, 0])
