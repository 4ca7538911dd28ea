"""Trot locomotion for the guide dog: gait clock, stance and swing control, saturation.

Modules (one system per file, the maths in pure functions):
:mod:`.gait` (``TrotGaitScheduler``), :mod:`.controller` (``TrotController``),
:mod:`.locomotion_controller` (the ``LocomotionController`` diagram), the pure controller
tick :mod:`.trot_step` with its gains :mod:`.trot_params`, and the pure helpers
:mod:`.force_distribution`, :mod:`.swing`, :mod:`.ground`, :mod:`.kinematics`.
"""

from guide_diagram.locomotion.controller import TrotController, TrotParams
from guide_diagram.locomotion.gait import GaitParams, TrotGaitScheduler
from guide_diagram.locomotion.locomotion_controller import LocomotionController

__all__ = [
    "GaitParams",
    "LocomotionController",
    "TrotController",
    "TrotGaitScheduler",
    "TrotParams",
]
