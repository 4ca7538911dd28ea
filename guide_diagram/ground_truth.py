"""Ground truth for logs and comparison plots only (never an input of a controller)."""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, Context, LeafSystem

from guide_diagram import terrain
from guide_diagram.terrain import TerrainParams


class TrueSlope(LeafSystem):
    """The true slope of the terrain the front camera looks at, in the heading direction.

    .. pydrake_system::

        name: TrueSlope
        input_ports:
        - robot_pose
        output_ports:
        - slope

    ``terrain.slope_ahead`` at the base pose (x, y, yaw): logged as ``phi_true``.
    """

    def __init__(self, params: TerrainParams) -> None:
        super().__init__()
        self._params = params
        self._pose_port = self.DeclareVectorInputPort("robot_pose", 3)
        self.DeclareVectorOutputPort(
            "slope", 1, self._calc_slope, prerequisites_of_calc={self._pose_port.ticket()}
        )

    def _calc_slope(self, context: Context, output: BasicVector) -> None:
        x, y, yaw = self._pose_port.Eval(context)
        output.SetAtIndex(0, terrain.slope_ahead(self._params, x, y, yaw))
