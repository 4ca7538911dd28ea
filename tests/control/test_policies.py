"""Tests of guide_diagram.control.policies: eq. (2)-(3) over a phi grid, SlopeScheduler."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guide_diagram.control.policies import PolicyParams, SlopeScheduler, scaling_factor

PHI = np.linspace(-0.6, 0.6, 241)  # rad, both signs, includes 0


def c_uphill(phi: float, a0: float, a1: float, a2: float, a3: float) -> float:
    """Eq. (2), written out case by case."""
    if phi >= 0.0:
        return a0 + a1 * math.tanh(a2 * phi)
    return a0 + a3 * math.tanh(a2 * phi)


def c_downhill(phi: float, a0: float, a1: float, a2: float, a3: float) -> float:
    """Eq. (3), written out case by case."""
    if phi >= 0.0:
        return a0 - a3 * math.tanh(a2 * phi)
    return a0 - a1 * math.tanh(a2 * phi)


# --------------------------------------------------------------------------- structure


def test_scheduler_ports():
    system = SlopeScheduler("U", "D")
    assert system.num_input_ports() == 1
    assert system.GetInputPort("slope").size() == 1
    assert system.num_output_ports() == 2
    assert system.GetOutputPort("requested_stiffness_scale").size() == 1
    assert system.GetOutputPort("damping_scale").size() == 1
    context = system.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 0
    assert context.num_continuous_states() == 0
    assert context.num_abstract_states() == 0
    # Stateless: both outputs are direct functions of the slope.
    slope = system.GetInputPort("slope").get_index()
    for name in ("requested_stiffness_scale", "damping_scale"):
        assert system.HasDirectFeedthrough(slope, system.GetOutputPort(name).get_index())


# --------------------------------------------------------------------------- eq. (2)-(3)


@pytest.mark.parametrize("policy, formula", [("U", c_uphill), ("D", c_downhill)])
def test_paper_gains_over_grid(policy, formula):
    expected = np.array([formula(p, 1.0, 1.0, 20.0, 0.5) for p in PHI])
    np.testing.assert_allclose(scaling_factor(policy, PHI), expected, rtol=0, atol=1e-14)
    for phi in PHI[::20]:
        assert scaling_factor(policy, float(phi)) == pytest.approx(
            formula(float(phi), 1.0, 1.0, 20.0, 0.5), abs=1e-14
        )


def test_nominal_is_one_everywhere():
    np.testing.assert_array_equal(scaling_factor("N", PHI), np.ones_like(PHI))
    assert scaling_factor("N", 0.3) == 1.0
    # Independent of the gains.
    assert scaling_factor("N", -0.2, PolicyParams(2.0, 3.0, 5.0, 1.5)) == 1.0


@pytest.mark.parametrize("a", [(1.0, 1.0, 20.0, 0.5), (2.0, 0.7, 5.0, 1.9), (0.4, 3.0, 50.0, 0.1)])
def test_other_gains_over_grid(a):
    params = PolicyParams(*a)
    np.testing.assert_allclose(
        scaling_factor("U", PHI, params), [c_uphill(p, *a) for p in PHI], atol=1e-14
    )
    np.testing.assert_allclose(
        scaling_factor("D", PHI, params), [c_downhill(p, *a) for p in PHI], atol=1e-14
    )


def test_hand_values():
    # tanh(20 * 0.05) = tanh(1)
    t1 = math.tanh(1.0)
    assert scaling_factor("U", 0.05) == pytest.approx(1.0 + t1, abs=1e-15)
    assert scaling_factor("U", -0.05) == pytest.approx(1.0 - 0.5 * t1, abs=1e-15)
    assert scaling_factor("D", 0.05) == pytest.approx(1.0 - 0.5 * t1, abs=1e-15)
    assert scaling_factor("D", -0.05) == pytest.approx(1.0 + t1, abs=1e-15)
    # 8.5 deg, the paper's maximum test slope
    phi = math.radians(8.5)
    assert scaling_factor("U", phi) == pytest.approx(1.0 + math.tanh(20 * phi), abs=1e-15)


def test_limits_with_paper_gains():
    """U -> alpha0 + alpha1 = 2 uphill, alpha0 - alpha3 = 0.5 downhill; D the opposite."""
    big = 2.0  # tanh(40) == 1 in double precision
    assert scaling_factor("U", big) == pytest.approx(2.0, abs=1e-12)
    assert scaling_factor("U", -big) == pytest.approx(0.5, abs=1e-12)
    assert scaling_factor("D", big) == pytest.approx(0.5, abs=1e-12)
    assert scaling_factor("D", -big) == pytest.approx(2.0, abs=1e-12)
    # Monotone: U increases with phi, D decreases; bounded by the limits.
    u, d = scaling_factor("U", PHI), scaling_factor("D", PHI)
    assert np.all(np.diff(u) > 0) and np.all(np.diff(d) < 0)
    assert np.all((u > 0.5) & (u < 2.0)) and np.all((d > 0.5) & (d < 2.0))
    # Greater than alpha0 uphill for U, smaller downhill (and the opposite for D).
    up, down = PHI > 0, PHI < 0
    assert np.all(u[up] > 1.0) and np.all(u[down] < 1.0)
    assert np.all(d[up] < 1.0) and np.all(d[down] > 1.0)


@pytest.mark.parametrize("policy", ["U", "D"])
def test_continuous_at_zero(policy):
    eps = 1e-9
    at0 = scaling_factor(policy, 0.0)
    assert at0 == 1.0  # alpha0
    assert scaling_factor(policy, eps) == pytest.approx(at0, abs=1e-6)
    assert scaling_factor(policy, -eps) == pytest.approx(at0, abs=1e-6)


def test_scalar_and_array_types():
    assert isinstance(scaling_factor("U", 0.1), float)
    assert isinstance(scaling_factor("D", np.float64(-0.1)), float)
    assert isinstance(scaling_factor("N", 0.0), float)
    grid = PHI[:240].reshape(12, 20)
    for policy in ("N", "U", "D"):
        out = scaling_factor(policy, grid)
        assert isinstance(out, np.ndarray) and out.shape == grid.shape
        np.testing.assert_array_equal(
            out.ravel(), [scaling_factor(policy, float(p)) for p in grid.ravel()]
        )
    # A plain list is an array input too.
    np.testing.assert_array_equal(scaling_factor("U", [0.1, -0.1]),
                                  scaling_factor("U", np.array([0.1, -0.1])))


def test_positive_for_random_valid_gains():
    rng = np.random.default_rng(1)
    phi = np.concatenate([np.linspace(-10.0, 10.0, 401), [-1e3, 1e3]])
    for _ in range(200):
        a0 = rng.uniform(0.05, 3.0)
        a3 = rng.uniform(0.0, 1.0) * a0 * 0.999
        params = PolicyParams(a0, rng.uniform(0.01, 5.0), rng.uniform(0.1, 100.0), max(a3, 1e-6))
        params.validate()
        for policy in ("N", "U", "D"):
            assert np.all(scaling_factor(policy, phi, params) > 0.0)


@pytest.mark.parametrize("bad", ["u", "X", "", "NU", None])
def test_invalid_policy_name(bad):
    with pytest.raises(ValueError, match="policy"):
        scaling_factor(bad, 0.1)


# --------------------------------------------------------------------------- SlopeScheduler


@pytest.mark.parametrize("k_policy, d_policy", [("N", "N"), ("U", "D"), ("D", "U"), ("U", "U")])
def test_scheduler_outputs_through_context(k_policy, d_policy):
    params = PolicyParams(1.0, 1.0, 20.0, 0.5)
    system = SlopeScheduler(k_policy, d_policy, params)
    context = system.CreateDefaultContext()
    formulas = {"N": lambda p, *a: 1.0, "U": c_uphill, "D": c_downhill}
    for phi in np.linspace(-0.3, 0.3, 13):
        system.GetInputPort("slope").FixValue(context, [phi])
        c_k = system.GetOutputPort("requested_stiffness_scale").Eval(context)[0]
        c_d = system.GetOutputPort("damping_scale").Eval(context)[0]
        assert c_k == pytest.approx(formulas[k_policy](phi, 1.0, 1.0, 20.0, 0.5), abs=1e-14)
        assert c_d == pytest.approx(formulas[d_policy](phi, 1.0, 1.0, 20.0, 0.5), abs=1e-14)


def test_scheduler_uses_its_gains():
    params = PolicyParams(1.5, 0.5, 10.0, 1.0)
    system = SlopeScheduler("U", "D", params)
    context = system.CreateDefaultContext()
    system.GetInputPort("slope").FixValue(context, [0.1])
    assert system.GetOutputPort("requested_stiffness_scale").Eval(context)[0] == pytest.approx(
        1.5 + 0.5 * math.tanh(1.0))
    assert system.GetOutputPort("damping_scale").Eval(context)[0] == pytest.approx(
        1.5 - 1.0 * math.tanh(1.0))


def test_scheduler_rejects_bad_arguments():
    with pytest.raises(ValueError, match="stiffness_policy"):
        SlopeScheduler("Q", "N")
    with pytest.raises(ValueError, match="damping_policy"):
        SlopeScheduler("N", "up")
    with pytest.raises(ValueError, match="alpha3"):
        SlopeScheduler("U", "U", PolicyParams(alpha0=1.0, alpha3=1.0))
    with pytest.raises(ValueError, match="alpha2"):
        SlopeScheduler("U", "U", PolicyParams(alpha2=0.0))
