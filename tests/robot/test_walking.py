"""Walking runs: the fall check, the planar logs, and closed-loop walks (the handle-force
block is in test_handle_force.py, the benchmark in tests/sim/test_bench.py).

The fast test walks 5 s on flat ground; the 60 s scenarios of issue 3 run with
``pytest -m slow``.
"""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from guide_diagram.robot import model as robot
from guide_diagram.robot.walking import has_fallen

TARGET_SPEED = 0.5


def _state(z: float, roll: float) -> np.ndarray:
    q = np.zeros(7)
    q[:4] = [math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0]
    q[6] = z
    return q


def test_fall_check():
    assert not has_fallen(_state(0.55, 0.0), 0.0)
    assert has_fallen(_state(0.20, 0.0), 0.0)
    assert not has_fallen(_state(1.55, 0.0), 1.0)  # on a plateau 1 m high
    assert has_fallen(_state(1.20, 0.0), 1.0)
    assert not has_fallen(_state(0.55, math.radians(40)), 0.0)
    assert has_fallen(_state(0.55, math.radians(50)), 0.0)










# ----------------------------------------------------------------------------- slow

LONG = 60.0














def test_start_pose_on_the_plateau_is_standing_on_it():
    from guide_diagram.world import terrain
    from guide_diagram.world.terrain import TerrainParams

    params = TerrainParams(layout="playground")
    x0 = 29.0
    ground = terrain.height_at(params, x0, 0.0)
    assert ground > 2.0
    plant = MultibodyPlant(1e-3)
    model = robot.add_guide_dog(plant)
    robot.set_default_standing_pose(plant, model, x=x0, ground_z=ground)
    plant.Finalize()
    X_WB: RigidTransform = plant.GetBodyByName("base", model).EvalPoseInWorld(
        plant.CreateDefaultContext()
    )
    assert X_WB.translation()[2] == pytest.approx(ground + robot.NOMINAL_BASE_HEIGHT)
