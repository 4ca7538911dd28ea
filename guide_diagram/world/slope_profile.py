"""Slope as a function of the reference arc length: a stand-in for the camera estimator.

Used with ``slope_source: profile`` (quick studies of the policies without rendering).
"""


import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from guide_diagram.validation import finite, non_negative, require


@dataclass
class SlopePoint:
    """One knot of a slope profile: slope ``phi`` [rad] at arc length ``s`` [m]."""

    s: float = 0.0
    phi: float = 0.0

    def __post_init__(self) -> None:
        self.validate()

    def validate(self, prefix: str = "slope_profile[0]") -> None:
        non_negative(self.s, f"{prefix}.s")
        finite(self.phi, f"{prefix}.phi")
        require(abs(self.phi) < math.pi / 2,
                f"{prefix}.phi must be within (-pi/2, pi/2) rad (got {self.phi})")





class SlopeProfile(LeafSystem):
    """phi(s) by linear interpolation between knots, held constant outside them.

    .. pydrake_system::

        name: SlopeProfile
        input_ports:
        - arc_length
        output_ports:
        - slope
    """

    def __init__(self, knots: Sequence[SlopePoint]) -> None:
        super().__init__()
        if len(knots) == 0:
            raise ValueError("slope_profile must not be empty")
        self._s = np.array([k.s for k in knots], dtype=float)
        self._phi = np.array([k.phi for k in knots], dtype=float)
        if np.any(np.diff(self._s) <= 0):
            raise ValueError("slope_profile arc lengths s must be strictly increasing")
        self._arc_length_port = self.DeclareVectorInputPort("arc_length", 1)
        self.DeclareVectorOutputPort(
            "slope", 1, self._calc_slope, prerequisites_of_calc={self._arc_length_port.ticket()}
        )

    def slope_at(self, s: float) -> float:
        return float(np.interp(s, self._s, self._phi))

    def _calc_slope(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self.slope_at(self._arc_length_port.Eval(context)[0]))
