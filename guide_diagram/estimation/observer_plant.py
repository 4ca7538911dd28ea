"""Plant shortcuts of the momentum observer, checked once against the general pydrake calls.

For a floating base, two shortcuts make the observer's tick cheaper; each is verified at a
generic configuration when the observer is built, and left unused (None) if the check fails:

- the gravity shift: accelerating the base by :math:`-g_W` in one inverse-dynamics call
  returns :math:`M \\dot v + C v - \\tau_g` (the equivalence principle), one call
  instead of an inverse-dynamics and a gravity call;
- the index of the base's [qw qx qy qz x y z] in q, so the base yaw and position are read
  from the state vector without a pose query.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces, RigidBody
from pydrake.systems.framework import Context

from guide_diagram.estimation import observer_frames as frames


def floating_base_shortcuts(
    plant: MultibodyPlant, context: Context, base: RigidBody, no_forces: MultibodyForces,
    mass: float,
) -> tuple[np.ndarray | None, int | None]:
    """(gravity shift of v̇ or None, start of the base's quaternion and position in q or None).

    ``context`` is the observer's plant context (cloned, not modified); ``mass`` [kg] sets
    the tolerance of the inverse-dynamics comparison.
    """
    if not base.is_floating_base_body():
        return None, None
    nq, nv = plant.num_positions(), plant.num_velocities()
    rng = np.random.default_rng(0)
    ctx = context.Clone()
    plant.SetPositions(ctx, plant.GetPositions(ctx) + rng.uniform(-0.3, 0.3, nq))
    X_WB = RigidTransform(RollPitchYaw(0.3, -0.2, 2.5), [0.1, 0.2, 0.5])
    plant.SetFreeBodyPose(ctx, base, X_WB)
    plant.SetVelocities(ctx, rng.uniform(-1.0, 1.0, nv))
    shift = np.zeros(nv)
    start = base.floating_velocities_start_in_v() + 3
    shift[start : start + 3] = -plant.gravity_field().gravity_vector()
    vd = rng.uniform(-1.0, 1.0, nv)
    shifted = plant.CalcInverseDynamics(ctx, vd + shift, no_forces)
    tau_g = plant.CalcGravityGeneralizedForces(ctx)
    gravity_shift = None
    if np.allclose(shifted, plant.CalcInverseDynamics(ctx, vd, no_forces) - tau_g,
                   rtol=1e-9, atol=1e-9 * mass):
        gravity_shift = shift
    k = base.floating_positions_start()
    q = plant.GetPositions(ctx)[k : k + 7]
    yaw_error = frames.yaw_of_quaternion(*q[:4]) - frames.yaw_of_rotation(X_WB.rotation().matrix())
    base_q = k if np.allclose(q[4:], X_WB.translation()) and abs(yaw_error) < 1e-12 else None
    return gravity_shift, base_q


def leg_maps(plant: MultibodyPlant, legs, joint_names, margin: float, feet=None, joints=None):
    """Per leg: the foot frame (``feet[i]``, default ``{leg}_FOOT``); (velocity index,
    actuator index) pairs of its joints (``joints[i]``, default ``{leg}_{joint}`` for
    ``joint_names``); their position indices with the limits less ``margin``; and the
    column selection of its Jacobian block (a slice when its speeds are adjacent).

    Returns (feet, vu_rows, limits, v_slice), lists in the order of ``legs``.
    """
    B = plant.MakeActuationMatrix()  # nv x nu permutation
    joints = joints or [[f"{leg}_{jn}" for jn in joint_names] for leg in legs]
    frames_, vu_rows, limits, v_slice = [], [], [], []
    for i, (leg, names) in enumerate(zip(legs, joints, strict=True)):
        frames_.append(plant.GetFrameByName(feet[i] if feet else f"{leg}_FOOT"))
        v, u, q, lo, hi = [], [], [], [], []
        for name in names:
            joint = plant.GetJointByName(name)
            if joint.num_velocities() != 1:
                raise ValueError(f"joint {name} must have one velocity")
            v.append(joint.velocity_start())
            q.append(joint.position_start())
            lo.append(float(joint.position_lower_limits()[0]) + margin)
            hi.append(float(joint.position_upper_limits()[0]) - margin)
            cols = np.flatnonzero(B[v[-1]])
            if cols.size != 1:
                raise ValueError(f"joint {name} must have exactly one actuator")
            u.append(int(cols[0]))
        vu_rows.append(list(zip(v, u, strict=True)))
        limits.append((q, lo, hi))
        adjacent = all(b - a == 1 for a, b in zip(v, v[1:], strict=False))
        v_slice.append(slice(v[0], v[0] + len(v)) if adjacent else np.array(v))
    return frames_, vu_rows, limits, v_slice
