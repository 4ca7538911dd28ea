"""The typed scenario: every block's parameters composed into one YAML-loadable object.

As in Drake's ``examples/hardware_sim``, each block owns its parameter dataclass beside its
code (``PolicyParams`` in :mod:`guide_diagram.control.policies`, ``TrotParams`` in
:mod:`guide_diagram.robot.locomotion`, ...) and :class:`Scenario` composes them under
field names that are also the YAML keys. :func:`load_scenario` reads a built-in scenario
or a YAML file with ``pydrake.common.yaml.yaml_load_typed``, applies a YAML text override,
and validates the whole before anything is built: errors name the file, the dotted field
and the rule (see :mod:`guide_diagram.validation`).
"""


import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path as FilePath

from pydrake.common.yaml import yaml_dump, yaml_load_data, yaml_load_file, yaml_load_typed

from guide_diagram.control.admittance import AdmittanceParams
from guide_diagram.control.path_config import PathConfig
from guide_diagram.control.policies import POLICIES, PolicyParams
from guide_diagram.control.tank import TankParams
from guide_diagram.estimation.momentum_observer import ObserverParams
from guide_diagram.estimation.slope_estimator import SlopeParams
from guide_diagram.robot.camera import CameraParams
from guide_diagram.robot.model import PlantParams
from guide_diagram.robot.senses import SensesParams
from guide_diagram.validation import finite_vector, integer, positive, require
from guide_diagram.world.human import HumanParams
from guide_diagram.world.scripted_wrench import ScriptedWrenchConfig
from guide_diagram.world.slope_profile import SlopePoint
from guide_diagram.world.terrain import TerrainParams

LOCOMOTION_MODES = ("trot", "ideal")
SLOPE_SOURCES = ("camera", "profile")


@dataclass
class Scenario:
    """Everything a run needs; YAML keys are these field names.

    ``locomotion``: ``trot`` (the walking MultibodyPlant quadruped) or ``ideal`` (the base
    integrates the velocity command exactly, the paper's assumption behind eq. (4), and the
    admittance sees the low-passed applied wrench).
    ``walk_command``: when set to (v_x, v_y, w_z), the run is the walking robot alone with
    that constant velocity command (no admittance; the issue-3 ``walk-*`` scenarios), with
    an optional constant force ``walk_handle_force_W`` (F_W) at the grip.
    ``slope_source``: ``camera`` (RANSAC on the simulated depth camera, Sec. V) or
    ``profile`` (phi as a piecewise-linear function of the reference arc length, given by
    ``slope_profile``; a stand-in for quick studies of the policies).
    ``senses``: the sensor models (:mod:`guide_diagram.robot.senses`), realistic by default.
    """

    name: str = "custom"
    locomotion: str = "trot"
    duration: float = 30.0
    seed: int = 0
    control_period: float = 0.01
    start_pose: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    path: PathConfig = field(default_factory=PathConfig)
    stiffness_policy: str = "N"
    damping_policy: str = "N"
    policy: PolicyParams = field(default_factory=PolicyParams)
    admittance: AdmittanceParams = field(default_factory=AdmittanceParams)
    tank: TankParams = field(default_factory=TankParams)
    observer: ObserverParams = field(default_factory=ObserverParams)
    plant: PlantParams = field(default_factory=PlantParams)
    slope_source: str = "camera"
    slope_profile: list[SlopePoint] = field(default_factory=list)
    terrain: TerrainParams = field(default_factory=lambda: TerrainParams(layout="flat"))
    camera: CameraParams = field(default_factory=CameraParams)
    slope: SlopeParams = field(default_factory=SlopeParams)
    senses: SensesParams = field(default_factory=SensesParams)
    scripted_wrench: list[ScriptedWrenchConfig] = field(default_factory=list)
    human: HumanParams = field(default_factory=lambda: HumanParams(enabled=False))
    walk_command: list[float] = field(default_factory=list)
    walk_handle_force_W: list[float] = field(default_factory=list)

    def validate(self) -> None:
        """Every block's parameters (with its field name as prefix), then the cross-checks."""
        require(isinstance(self.name, str) and self.name != "",
                f"name must be a non-empty string (got {self.name!r})")
        require(self.locomotion in LOCOMOTION_MODES,
                f"locomotion must be one of {LOCOMOTION_MODES} (got {self.locomotion!r})")
        require(self.slope_source in SLOPE_SOURCES,
                f"slope_source must be one of {SLOPE_SOURCES} (got {self.slope_source!r})")
        for name in ("stiffness_policy", "damping_policy"):
            require(getattr(self, name) in POLICIES,
                    f"{name} must be one of {POLICIES} (got {getattr(self, name)!r})")
        positive(self.duration, "duration")
        require(self.duration <= MAX_DURATION,
                f"duration must be <= {MAX_DURATION:g} s (got {self.duration})")
        positive(self.control_period, "control_period")
        require(self.control_period <= MAX_CONTROL_PERIOD,
                f"control_period must be <= {MAX_CONTROL_PERIOD} s, the loop it drives "
                f"(got {self.control_period})")
        integer(self.seed, "seed", low=0, high=2**31 - 1)
        finite_vector(self.start_pose, "start_pose", 3)
        for name in ("path", "policy", "admittance", "tank", "observer", "plant", "terrain",
                     "camera", "slope", "senses", "human"):
            getattr(self, name).validate(name)
        for i, w in enumerate(self.scripted_wrench):
            w.validate(f"scripted_wrench[{i}]")
        for i, point in enumerate(self.slope_profile):
            point.validate(f"slope_profile[{i}]")
        require(len(self.walk_command) in (0, 3), "walk_command must be [] or [v_x, v_y, w_z]")
        finite_vector(self.walk_command, "walk_command")
        require(len(self.walk_handle_force_W) in (0, 3),
                "walk_handle_force_W must be [] or [f_x, f_y, f_z]")
        finite_vector(self.walk_handle_force_W, "walk_handle_force_W")
        if self.walk_command:
            require(self.locomotion == "trot", "walk_command needs locomotion: trot")
        if self.slope_source == "profile":
            require(len(self.slope_profile) > 0,
                    "slope_profile must not be empty when slope_source is 'profile'")
        knots = [p.s for p in self.slope_profile]
        require(all(b > a for a, b in zip(knots, knots[1:], strict=False)),
                "slope_profile arc lengths s must be strictly increasing")


#: Longest run a scenario may ask for [s] (a study trial is about 70 s; slope-tank 180 s).
MAX_DURATION = 3600.0
#: Longest control period [s]: the admittance loop runs at 100 Hz (paper Sec. V).
MAX_CONTROL_PERIOD = 0.05


SCENARIO_DIR = FilePath(__file__).resolve().parent.parent / "scenarios"


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``guide_diagram/scenarios``."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def _field_that_fails(schema: type, raw: object, prefix: str = "") -> str | None:
    """Dotted name of the first key of the YAML data ``raw`` that does not load into ``schema``.

    ``yaml_load_typed`` reports a value of the wrong type without its key ("could not
    convert string to float: 'abc'"); this loads the keys one at a time to name it.
    """
    if not isinstance(raw, dict):
        return None
    hints = typing.get_type_hints(schema)
    for key, value in raw.items():
        if key not in hints:
            continue  # unknown keys are named by yaml_load_typed itself
        name = f"{prefix}{key}"
        try:
            yaml_load_typed(schema=schema, data=yaml_dump({key: value}))
            continue
        except (RuntimeError, ValueError, TypeError):
            pass
        sub = hints[key]
        if dataclasses.is_dataclass(sub):
            return _field_that_fails(sub, value, f"{name}.") or name
        args = typing.get_args(sub)
        if typing.get_origin(sub) is list and isinstance(value, list) and len(args) == 1:
            for i, item in enumerate(value):
                if dataclasses.is_dataclass(args[0]):
                    inner = _field_that_fails(args[0], item, f"{name}[{i}].")
                    if inner:
                        return inner
        return name
    return None


def _load_error(e: Exception, raw_loader) -> str:
    """The message of a YAML loading error, prefixed with the failing field when known."""
    try:
        name = _field_that_fails(Scenario, raw_loader())
    except Exception:  # noqa: BLE001 (best effort: the original message is kept)
        name = None
    return f"{name}: {e}" if name and name not in str(e) else str(e)


def load_scenario(name_or_path: str | FilePath, overrides: str | None = None) -> Scenario:
    """Load a built-in scenario by name, or a YAML file, then an optional YAML text override.

    Raises ``ValueError`` naming the file and the problem (unknown keys, wrong types,
    impossible values) before anything is simulated.
    """
    candidate = FilePath(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        filename = candidate
    else:
        filename = SCENARIO_DIR / f"{name_or_path}.yaml"
        if not filename.exists():
            raise ValueError(
                f"unknown scenario {name_or_path!r}: not a file and not one of "
                f"{builtin_scenarios()}"
            )
    if not filename.exists():
        raise ValueError(f"scenario file {filename} does not exist")
    source = f"scenario file {filename}"
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(filename))
    except (RuntimeError, ValueError, TypeError) as e:
        message = _load_error(e, lambda: yaml_load_file(str(filename)))
        raise ValueError(f"{source}: {message}") from e
    if overrides:
        source += " with overrides"
        try:
            scenario = yaml_load_typed(schema=Scenario, data=overrides, defaults=scenario)
        except (RuntimeError, ValueError, TypeError) as e:
            message = _load_error(e, lambda: yaml_load_data(overrides))
            raise ValueError(f"{source}: in the overrides: {message}") from e
    if scenario.name == "custom":
        scenario.name = filename.stem
    try:
        scenario.validate()
    except ValueError as e:
        raise ValueError(f"{source}: {e}") from e
    return scenario
