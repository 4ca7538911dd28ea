"""guide_diagram: the slope-aware variable-admittance robot guide dog as a Drake diagram.

The folders are the architecture (``docs/design.md`` draws it):

- ``control/``: the paper's blocks of Sec. IV-A–C: path reference, scaling policies
  (eq. 2–3), energy tank (eq. 5–6), variable admittance and velocity command (eq. 1, 4);
- ``estimation/``: what the robot infers: the momentum observer (Sec. IV-D), its
  low-pass (Sec. V), the slope estimator on the depth camera (Sec. V);
- ``robot/``: the quadruped model, camera, handle and grip, base state, the ideal base
  and its scene, and ``robot/locomotion/`` (the trot controller behind velocity commands);
- ``world/``: what the robot does not know: terrain, the simulated user, scripted
  wrenches, a slope profile, ground truth;
- ``sim/``: the scenario, building the diagram (``diagram.py``) and running it
  (``run.py``, ``outputs.py``);
- ``evaluation/``: metrics and figures computed from logs;
- ``study/``: the L9 study: design, data, statistics, report, trials and their executor;
- ``analysis/``: passivity and the estimator chain's frequency response.

Rules (a test parses the imports and holds them): ``control/`` and ``estimation/`` import
nothing from ``world/``, ``sim/``, ``study/`` or ``evaluation/``; ``evaluation/`` reads logs
and summaries, never the builder; no import cycles; function-local imports only for heavy
optional modules (open3d, dask, matplotlib, tqdm) and for the simulator inside workers.

The public names below are importable from ``guide_diagram`` itself (loaded on first use,
so ``import guide_diagram`` stays light).
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module that defines it.
_PUBLIC: dict[str, str] = {
    "Scenario": "guide_diagram.sim.scenario",
    "load_scenario": "guide_diagram.sim.scenario",
    "PolicyParams": "guide_diagram.control.policies",
    "scaling_factor": "guide_diagram.control.policies",
    "SlopeScheduler": "guide_diagram.control.policies",
    "AdmittanceParams": "guide_diagram.control.admittance",
    "VariableAdmittance": "guide_diagram.control.admittance",
    "TankParams": "guide_diagram.control.tank",
    "tank_step": "guide_diagram.control.tank",
    "EnergyTank": "guide_diagram.control.tank",
    "Line": "guide_diagram.control.path",
    "Arc": "guide_diagram.control.path",
    "Path": "guide_diagram.control.path",
    "PathReference": "guide_diagram.control.path_reference",
    "ObserverParams": "guide_diagram.estimation.momentum_observer",
    "MomentumObserver": "guide_diagram.estimation.momentum_observer",
    "DiscreteLowPass": "guide_diagram.estimation.low_pass",
    "DriveCalibrationParams": "guide_diagram.estimation.drive_calibration",
    "DriveCalibration": "guide_diagram.estimation.drive_calibration",
    "SlopeParams": "guide_diagram.estimation.slope_estimator",
    "estimate_slope": "guide_diagram.estimation.slope_estimator",
    "SlopeEstimator": "guide_diagram.estimation.slope_estimator",
    "build_guide_diagram": "guide_diagram.sim.diagram",
    "simulate": "guide_diagram.sim.run",
    "run": "guide_diagram.sim.run",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'guide_diagram' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
