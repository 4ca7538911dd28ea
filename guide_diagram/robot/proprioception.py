"""What a torque-controlled robot's drives measure: joint angles, speeds and torques, with errors.

:class:`Proprioception` takes the plant state and the commanded joint torques and outputs
what the drives report: the state with noise on the joint positions and velocities (the
floating base's pose and twist, which a real robot gets from its state estimator, pass
through exact: that estimator is not modelled), and the torques with a constant bias per
joint and white noise. The values are of the class of ANYmal's series-elastic drives
(ANYdrive: Hutter et al., "ANYmal - a highly mobile and dynamic quadrupedal robot",
IROS 2016; Bodie et al., "ANYpulator", 2016), whose joint torque is read from the spring
deflection between two absolute encoders; the exact figures of a given drive differ, so
these are orders of magnitude, not a datasheet:

* ``encoder_noise`` 1e-4 rad (RMS, white): a 17-bit absolute joint encoder resolves
  2 pi / 2^17 = 4.8e-5 rad; with its electrical noise about twice that.
* ``velocity_noise`` 0.02 rad/s (RMS, white): the drive differentiates the encoder and
  low-passes it; the raw backward difference of 1e-4 rad noise at 1 kHz would be
  0.14 rad/s, and a filter of some tens of Hz brings it to a few hundredths.
* ``torque_bias`` 0.3 N m (RMS over joints, constant for a run) and ``torque_noise``
  0.3 N m (RMS, white): spring-deflection torque sensing of ANYdrive class is given as
  about 0.1-1 N m accuracy; 0.3 is the geometric middle of that range. The plant applies
  the commanded torque exactly, so "measured torque" = commanded + bias + noise: the
  sensor's error is all the observer sees of the drive.

The noise of plant tick k (``period``, the plant's 1 ms) is a function of (seed, k) only:
drawn in blocks of :data:`BLOCK` ticks from ``numpy.random.default_rng((seed, 1, block))``
(the biases from ``(seed, 0)``), so runs are reproducible and the system has no state.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointIndex
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from guide_diagram.validation import in_range, positive, require

#: Ticks of noise drawn at once (a cache of a pure function of (seed, block)).
BLOCK = 1000


@dataclass
class ProprioceptionParams:
    """Joint sensing errors of ANYdrive-class drives (sources in the module docstring).

    Attributes:
        enabled: apply the model (True by default); False: the exact plant signals.
        encoder_noise: joint position noise (rad, RMS).
        velocity_noise: joint velocity noise (rad/s, RMS).
        torque_bias: RMS of the constant per-joint torque bias (N m).
        torque_noise: joint torque noise (N m, RMS).
    """

    enabled: bool = True
    encoder_noise: float = 1e-4
    velocity_noise: float = 0.02
    torque_bias: float = 0.3
    torque_noise: float = 0.3

    def __post_init__(self) -> None:
        self.validate()

    def validate(self, prefix: str = "senses.proprioception") -> None:
        require(isinstance(self.enabled, bool), f"{prefix}.enabled must be true or false")
        in_range(self.encoder_noise, 0.0, 0.1, f"{prefix}.encoder_noise", " rad")
        in_range(self.velocity_noise, 0.0, 10.0, f"{prefix}.velocity_noise", " rad/s")
        in_range(self.torque_bias, 0.0, 20.0, f"{prefix}.torque_bias", " N m")
        in_range(self.torque_noise, 0.0, 20.0, f"{prefix}.torque_noise", " N m")


def joint_indices(plant: MultibodyPlant) -> tuple[np.ndarray, np.ndarray]:
    """(position indices, velocity indices) of the plant's one-dof joints in its state."""
    q_idx, v_idx = [], []
    for i in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(i))
        if joint.num_positions() == 1 and joint.num_velocities() == 1:
            q_idx.append(joint.position_start())
            v_idx.append(plant.num_positions() + joint.velocity_start())
    return np.array(q_idx, int), np.array(v_idx, int)


class Proprioception(LeafSystem):
    """The drives' readings of the joint state and torques.

    .. pydrake_system::

        name: Proprioception
        input_ports:
        - state
        - joint_torques
        output_ports:
        - measured_state
        - measured_torques

    ``state``: the plant state (q, v); ``measured_state``: the same with
    ``encoder_noise`` on the joint positions and ``velocity_noise`` on the joint
    velocities. ``joint_torques``: the commanded (applied) torques; ``measured_torques``:
    plus the bias and the noise. The noise of time t is that of tick round(t / period).
    """

    def __init__(self, plant: MultibodyPlant, params: ProprioceptionParams, seed: int = 0,
                 period: float = 1e-3) -> None:
        super().__init__()
        params.validate()
        positive(period, "period")
        self._params, self._seed, self._period = params, int(seed), float(period)
        self._q_idx, self._v_idx = joint_indices(plant)
        self._nu = plant.num_actuated_dofs()
        bias_rng = np.random.default_rng((self._seed, 0))
        self._bias = params.torque_bias * bias_rng.standard_normal(self._nu)
        self._block_index = -1
        self._block = np.zeros((BLOCK, 2 * len(self._q_idx) + self._nu))
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._torque_port = self.DeclareVectorInputPort("joint_torques", self._nu)
        self.DeclareVectorOutputPort(
            "measured_state", plant.num_multibody_states(), self._calc_state,
            prerequisites_of_calc={self._state_port.ticket(), self.time_ticket()})
        self.DeclareVectorOutputPort(
            "measured_torques", self._nu, self._calc_torques,
            prerequisites_of_calc={self._torque_port.ticket(), self.time_ticket()})

    @property
    def torque_bias(self) -> np.ndarray:
        """The per-joint torque bias of this run (N m)."""
        return self._bias.copy()

    def noise(self, t: float) -> np.ndarray:
        """Unit-variance noise of the tick at time t: joint q, joint v, torques."""
        k = int(math.floor(t / self._period + 0.5))
        block, row = divmod(k, BLOCK)
        if block != self._block_index:
            rng = np.random.default_rng((self._seed, 1, block))
            self._block = rng.standard_normal(self._block.shape)
            self._block_index = block
        return self._block[row]

    def _calc_state(self, context: Context, output: BasicVector) -> None:
        x = self._state_port.Eval(context).copy()
        e = self.noise(context.get_time())
        n = len(self._q_idx)
        x[self._q_idx] += self._params.encoder_noise * e[:n]
        x[self._v_idx] += self._params.velocity_noise * e[n:2 * n]
        output.SetFromVector(x)

    def _calc_torques(self, context: Context, output: BasicVector) -> None:
        tau = self._torque_port.Eval(context)
        e = self.noise(context.get_time())
        n = len(self._q_idx)
        output.SetFromVector(tau + self._bias + self._params.torque_noise * e[2 * n:])
