"""The robot's senses as a scenario block: what its camera and its drives really measure.

``Scenario.senses`` (:class:`SensesParams`) composes the sensor models, each beside its
system: ``depth`` (:class:`~guide_diagram.robot.depth_senses.DepthSensesParams`, the D435's
noise, quantisation and missing pixels) and ``proprioception``
(:class:`~guide_diagram.robot.proprioception.ProprioceptionParams`, the drives' joint
encoder, velocity and torque errors, read by the momentum observer). All are on by
default; ``enabled: false`` in a block gives the exact signal of the simulation (the
ideal senses every result before them was measured with). YAML::

    senses:
      depth: {enabled: false}
"""

from dataclasses import dataclass, field

from guide_diagram.robot.depth_senses import DepthSensesParams
from guide_diagram.robot.proprioception import ProprioceptionParams


@dataclass
class SensesParams:
    """The sensor models of the robot (each block documents its defaults and sources)."""

    depth: DepthSensesParams = field(default_factory=DepthSensesParams)
    proprioception: ProprioceptionParams = field(default_factory=ProprioceptionParams)

    def __post_init__(self) -> None:
        self.validate()

    def validate(self, prefix: str = "senses") -> None:
        self.depth.validate(f"{prefix}.depth")
        self.proprioception.validate(f"{prefix}.proprioception")

    @classmethod
    def ideal(cls) -> "SensesParams":
        """Every sensor exact (every model disabled)."""
        return cls(depth=DepthSensesParams(enabled=False),
                   proprioception=ProprioceptionParams(enabled=False))
