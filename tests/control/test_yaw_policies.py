"""Yaw scaling policies (angular variable admittance) and the tank's yaw bookkeeping."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from guide_diagram.control.path import Arc, Line, Path
from guide_diagram.control.policies import scaling_factor
from guide_diagram.control.tank import TankParams, tank_step, tank_step_planar
from guide_diagram.control.yaw_policies import (
    YawPolicyParams,
    YawScheduler,
    curvature_factor,
    turning_ahead,
    yaw_scaling_factor,
)

R = 1.75


def curve() -> Path:
    return Path([Line([1.0, -R], [9.0, -R]), Arc([9.0, 0.0], R, -math.pi / 2, math.pi / 2),
                 Line([9.0, R], [1.0, R])])


def test_turning_ahead_is_the_heading_change_of_the_window():
    path = curve()
    assert turning_ahead(path, 0.0, 1.5) == 0.0  # on the first line, the arc 8 m ahead
    assert turning_ahead(path, 7.0, 1.5) == pytest.approx(0.5 / R)  # 0.5 m of arc ahead
    assert turning_ahead(path, 9.0, 1.5) == pytest.approx(1.5 / R)  # inside the arc
    assert turning_ahead(path, path.length, 1.5) == 0.0  # cut at the end


def test_curvature_factor_formula_and_bounds():
    path = curve()
    p = YawPolicyParams(alpha_c=1.0, lookahead=1.5)
    assert curvature_factor(path, 0.0, p) == 1.0
    inside = curvature_factor(path, 9.0, p)
    assert inside == pytest.approx(1.0 + math.tanh(1.5 / R))
    assert 1.0 <= inside < 2.0
    assert curvature_factor(path, 9.0, YawPolicyParams(alpha_c=0.5)) == pytest.approx(
        1.0 + 0.5 * math.tanh(1.5 / R))


def test_slope_policies_are_those_of_eq_2_3_and_c_needs_a_path():
    for policy in ("N", "U", "D"):
        assert yaw_scaling_factor(policy, 0.1, 0.0) == scaling_factor(policy, 0.1)
    with pytest.raises(ValueError, match="needs the path"):
        yaw_scaling_factor("C", 0.0, 0.0)
    with pytest.raises(ValueError, match="one of"):
        yaw_scaling_factor("X", 0.0, 0.0)
    with pytest.raises(ValueError, match="alpha_c"):
        YawPolicyParams(alpha_c=0.0)


def test_yaw_scheduler_outputs():
    path = curve()
    builder = DiagramBuilder()
    sched = builder.AddSystem(YawScheduler(path, "C", "U"))
    slope = builder.AddSystem(ConstantVectorSource([0.1]))
    s = builder.AddSystem(ConstantVectorSource([9.0]))
    builder.Connect(slope.get_output_port(), sched.GetInputPort("slope"))
    builder.Connect(s.get_output_port(), sched.GetInputPort("arc_length"))
    diagram = builder.Build()
    ctx = sched.GetMyContextFromRoot(diagram.CreateDefaultContext())
    c_k = sched.GetOutputPort("requested_yaw_stiffness_scale").Eval(ctx)[0]
    c_d = sched.GetOutputPort("yaw_damping_scale").Eval(ctx)[0]
    assert c_k == pytest.approx(curvature_factor(path, 9.0))
    assert c_d == pytest.approx(scaling_factor("U", 0.1))


def test_tank_planar_equals_tank_step_without_yaw_change():
    params = TankParams()
    args = dict(pose_error=[0.1, -0.05, 0.2], velocity_error=[0.2, 0.1, 0.0],
                damping=np.eye(2) * 30.0, k_nominal=40.0, dt=0.01, params=params)
    for c_req in (0.5, 1.0, 2.0, 50.0):
        e1, c1 = tank_step(0.5, 1.0, c_req, **args)
        e2, c2, cy = tank_step_planar(0.5, 1.0, c_req, 1.0, 1.0, k_yaw=4.0, **args)
        assert (e1, c1) == (e2, c2) and cy == 1.0


def test_tank_pays_and_gates_the_yaw_change():
    params = TankParams(e_min=0.1, e_max=3.0, e_init=0.5)
    ep = [0.0, 0.0, 0.5]
    zero = dict(velocity_error=[0.0, 0.0, 0.0], damping=np.eye(2), k_nominal=40.0,
                k_yaw=4.0, dt=0.01, params=params)
    e, c, cy = tank_step_planar(0.5, 1.0, 1.0, 1.0, 1.5, ep, **zero)
    assert cy == 1.5 and e == pytest.approx(0.5 - 0.5 * 0.5 * 4.0 * 0.25)
    # A change that would empty the tank below e_min is refused (eq. 6), the scale held.
    e, c, cy = tank_step_planar(0.5, 1.0, 1.0, 1.0, 3.0, ep, **zero)
    assert cy == 1.0 and e == 0.5
    # Releasing yaw stiffness gives energy back.
    e, c, cy = tank_step_planar(0.5, 1.0, 1.0, 2.0, 1.0, ep, **zero)
    assert cy == 1.0 and e == pytest.approx(0.5 + 0.5 * 4.0 * 0.25)
    # Tank off: every request passes, the level unbounded.
    off = {**zero, "params": TankParams(enabled=False)}
    e, c, cy = tank_step_planar(0.5, 1.0, 1.0, 1.0, 3.0, ep, **off)
    assert cy == 3.0 and e < 0.1


def test_energy_tank_applies_the_yaw_request_through_the_gate(admittance_params):
    from guide_diagram.control.tank import EnergyTank

    system = EnergyTank(TankParams(), admittance_params)
    context = system.CreateDefaultContext()
    for name, value in (("pose_error", [0.0, 0.0, 0.3]), ("velocity_error", [0.0, 0.0, 0.0]),
                        ("requested_stiffness_scale", [1.0]), ("damping_scale", [1.0]),
                        ("requested_yaw_stiffness_scale", [1.4])):
        system.GetInputPort(name).FixValue(context, value)
    updated = system.EvalUniquePeriodicDiscreteUpdate(context)
    values = sorted(updated.get_vector(i).GetAtIndex(0) for i in range(3))
    k_yaw = admittance_params.resolved().k_yaw
    paid = 0.5 * 0.4 * k_yaw * 0.09
    assert values == pytest.approx(sorted([0.5 - paid, 1.0, 1.4]))
