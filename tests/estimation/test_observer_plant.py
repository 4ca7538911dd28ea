"""Tests of guide_diagram.estimation.observer_plant: the floating-base shortcuts are found
on the guide dog and agree with the general pydrake calls."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from guide_diagram.estimation.observer_plant import floating_base_shortcuts
from guide_diagram.robot import model as robot


def _guide_dog():
    plant = MultibodyPlant(0.0)
    model = robot.add_guide_dog(plant)
    plant.Finalize()
    return plant, plant.GetBodyByName(robot.BASE_BODY, model)


def test_shortcuts_found_and_exact_on_the_guide_dog():
    plant, base = _guide_dog()
    ctx = plant.CreateDefaultContext()
    forces = MultibodyForces(plant)
    mass = plant.CalcTotalMass(ctx)
    shift, base_q = floating_base_shortcuts(plant, ctx, base, forces, mass)
    assert base_q == base.floating_positions_start()
    assert shift is not None
    # The shift is the base accelerated by -g: it turns one RNEA into M vd + C v - tau_g.
    rng = np.random.default_rng(3)
    plant.SetVelocities(ctx, rng.uniform(-1, 1, plant.num_velocities()))
    vd = rng.uniform(-1, 1, plant.num_velocities())
    direct = plant.CalcInverseDynamics(ctx, vd, forces) - plant.CalcGravityGeneralizedForces(ctx)
    np.testing.assert_allclose(plant.CalcInverseDynamics(ctx, vd + shift, forces), direct,
                               rtol=1e-9, atol=1e-9 * mass)
    # The context passed in is left untouched.
    np.testing.assert_array_equal(plant.GetPositions(ctx), plant.GetPositions(
        plant.CreateDefaultContext()))


def test_no_shortcuts_without_a_floating_base():
    plant = MultibodyPlant(0.0)
    model = robot.add_guide_dog(plant)
    base = plant.GetBodyByName(robot.BASE_BODY, model)
    plant.WeldFrames(plant.world_frame(), base.body_frame())
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    assert floating_base_shortcuts(plant, ctx, base, MultibodyForces(plant), 50.0) == (None, None)


def test_leg_maps_of_the_guide_dog():
    """Each leg's joints map to one velocity and one actuator, speeds adjacent (a slice)."""
    from pydrake.systems.framework import DiagramBuilder

    from guide_diagram.estimation.observer_plant import leg_maps
    from guide_diagram.robot import model as robot

    plant, _, _ = robot.add_plant(DiagramBuilder())
    feet, vu_rows, limits, v_slice = leg_maps(plant, robot.LEGS, ("HAA", "HFE", "KFE"), 0.02)
    assert [f.name() for f in feet] == list(robot.FOOT_FRAMES)
    B = plant.MakeActuationMatrix()
    for rows, (q, lo, hi), cols in zip(vu_rows, limits, v_slice, strict=True):
        assert len(rows) == 3 and all(B[v, u] == 1.0 for v, u in rows)
        assert isinstance(cols, slice) and cols.stop - cols.start == 3
        assert all(a < b for a, b in zip(lo, hi, strict=True)) and len(q) == 3
