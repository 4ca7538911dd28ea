"""Parameters of the guide-dog system and the typed scenario.

Every parameter is a dataclass whose defaults are the paper's values (Sec. V–VI); a
:class:`Scenario` gathers them and is loaded from YAML with
``pydrake.common.yaml.yaml_load_typed``. ``validate()`` raises :class:`ValueError` naming the
field and the rule (``"policy.alpha3 must be < policy.alpha0"``).

Parameters of blocks that live in other modules (terrain, camera, slope estimator,
locomotion) are defined beside those blocks and referenced here.
"""


import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Union

from pydrake.common.yaml import yaml_dump, yaml_load_data, yaml_load_file, yaml_load_typed

from guide_diagram.camera import CameraParams
from guide_diagram.slope import SlopeParams
from guide_diagram.terrain import TerrainParams

POLICIES = ("N", "U", "D")
LOCOMOTION_MODES = ("trot", "ideal")
SLOPE_SOURCES = ("camera", "profile")
HUMAN_EVENT_KINDS = ("stop", "hold_back", "pull_back")


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


def _positive(value: float | None, name: str) -> None:
    _require(
        value is not None and math.isfinite(value) and value > 0,
        f"{name} must be a finite number > 0 (got {value!r})",
    )


def _finite(value: float, name: str) -> None:
    _require(math.isfinite(value), f"{name} must be finite (got {value!r})")


@dataclass
class PolicyParams:
    """Gains of the slope scaling policies, eq. (2)–(3): positive, with alpha3 < alpha0."""

    alpha0: float = 1.0
    alpha1: float = 1.0
    alpha2: float = 20.0
    alpha3: float = 0.5

    def validate(self, prefix: str = "policy") -> None:
        for name in ("alpha0", "alpha1", "alpha2", "alpha3"):
            _positive(getattr(self, name), f"{prefix}.{name}")
        _require(
            self.alpha3 < self.alpha0,
            f"{prefix}.alpha3 must be < {prefix}.alpha0 "
            f"(got {self.alpha3} and {self.alpha0}); it keeps c_U and c_D > 0 for every slope",
        )


@dataclass
class AdmittanceParams:
    """Admittance of eq. (1): M = diag(m, m, I_zz), K = diag(c_k k_N, c_k k_N, k_psi), D likewise.

    ``mass`` [kg] and ``inertia_zz`` [kg m^2] are the robot's (Sec. V: the diagonal of the
    robot's mass matrix); ``None`` means "read them from the robot model" and is filled in by
    :func:`resolve_admittance`. ``None`` for ``k_yaw``, ``d_nominal``, ``d_yaw`` means derived as
    in the paper: k_psi = k_N I_zz / m, d_N = 2 sqrt(k_N m), d_psi = 2 sqrt(k_psi I_zz)
    (critical damping). ``kp`` is the diagonal of K_P of eq. (4) [1/s].
    """

    mass: float | None = None
    inertia_zz: float | None = None
    k_nominal: float = 40.0
    k_yaw: float | None = None
    d_nominal: float | None = None
    d_yaw: float | None = None
    kp: list[float] = field(default_factory=lambda: [5.0, 5.0, 5.0])

    def resolved(
        self, mass: float | None = None, inertia_zz: float | None = None
    ) -> "AdmittanceParams":
        """A copy with mass and inertia filled in (if given) and the derived gains computed."""
        m = self.mass if self.mass is not None else mass
        izz = self.inertia_zz if self.inertia_zz is not None else inertia_zz
        _positive(m, "admittance.mass")
        _positive(izz, "admittance.inertia_zz")
        self.validate()  # explicit gains are checked before anything is derived from them
        k_yaw = self.k_yaw if self.k_yaw is not None else self.k_nominal * izz / m
        d_nominal = (
            self.d_nominal if self.d_nominal is not None else 2.0 * math.sqrt(self.k_nominal * m)
        )
        d_yaw = self.d_yaw if self.d_yaw is not None else 2.0 * math.sqrt(k_yaw * izz)
        out = dataclasses.replace(
            self, mass=m, inertia_zz=izz, k_yaw=k_yaw, d_nominal=d_nominal, d_yaw=d_yaw,
            kp=list(self.kp),
        )
        out.validate()
        return out

    def validate(self, prefix: str = "admittance") -> None:
        for name in ("mass", "inertia_zz", "k_yaw", "d_nominal", "d_yaw"):
            value = getattr(self, name)
            if value is not None:
                _positive(value, f"{prefix}.{name}")
        _positive(self.k_nominal, f"{prefix}.k_nominal")
        _require(len(self.kp) == 3, f"{prefix}.kp must have 3 entries (got {len(self.kp)})")
        for i, k in enumerate(self.kp):
            _positive(k, f"{prefix}.kp[{i}]")

    @property
    def is_resolved(self) -> bool:
        return None not in (self.mass, self.inertia_zz, self.k_yaw, self.d_nominal, self.d_yaw)

    def summary(self) -> dict[str, float]:
        """The numbers ``summary.json`` reports."""
        return {
            name: float(getattr(self, name))
            for name in ("mass", "inertia_zz", "k_nominal", "k_yaw", "d_nominal", "d_yaw")
        }


@dataclass
class TankParams:
    """Energy tank of eq. (5)–(6) [J]: e_min < e_init <= e_max.

    ``enabled = False`` passes every requested stiffness change through (the ``tank-off``
    scenario): the tank level is still integrated by eq. (5), without bounds, to show the
    energy the stiffness changes inject.
    """

    e_min: float = 0.1
    e_max: float = 3.0
    e_init: float = 0.5
    enabled: bool = True

    def validate(self, prefix: str = "tank") -> None:
        for name in ("e_min", "e_max", "e_init"):
            _finite(getattr(self, name), f"{prefix}.{name}")
        _require(self.e_min >= 0, f"{prefix}.e_min must be >= 0 (got {self.e_min})")
        _require(
            self.e_min < self.e_init <= self.e_max,
            f"{prefix} must satisfy e_min < e_init <= e_max "
            f"(got {self.e_min}, {self.e_init}, {self.e_max})",
        )


@dataclass
class ObserverParams:
    """Momentum observer gain K_o = gain I6 [1/s] and its low-pass y_k = a y_k-1 + (1-a) x_k."""

    gain: float = 5.0
    filter_alpha: float = 0.99
    filter_period: float = 0.01
    period: float = 0.0025

    def validate(self, prefix: str = "observer") -> None:
        _positive(self.gain, f"{prefix}.gain")
        _require(
            0.0 <= self.filter_alpha < 1.0,
            f"{prefix}.filter_alpha must be in [0, 1) (got {self.filter_alpha})",
        )
        _positive(self.filter_period, f"{prefix}.filter_period")
        _positive(self.period, f"{prefix}.period")


@dataclass
class Line:
    """YAML form of a straight path segment (``!Line {start: [x, y], end: [x, y]}``) [m]."""

    start: list[float] = field(default_factory=lambda: [0.0, 0.0])
    end: list[float] = field(default_factory=lambda: [1.0, 0.0])


@dataclass
class Arc:
    """YAML form of a circular path segment [m, rad], running from theta_start to theta_end."""

    center: list[float] = field(default_factory=lambda: [0.0, 0.0])
    radius: float = 1.0
    theta_start: float = 0.0
    theta_end: float = 1.0


@dataclass
class PathConfig:
    """The reference path: segments in F_W and the nominal speed [m/s]."""

    speed: float = 0.5
    segments: list[Union[Line, Arc]] = field(  # noqa: UP007 (yaml_load_typed needs typing.Union)
        default_factory=lambda: [Line([0.0, 0.0], [20.0, 0.0])]
    )

    def validate(self, prefix: str = "path") -> None:
        _positive(self.speed, f"{prefix}.speed")
        _require(len(self.segments) > 0, f"{prefix}.segments must not be empty")
        for i, seg in enumerate(self.segments):
            points = [seg.start, seg.end] if isinstance(seg, Line) else [seg.center]
            for p in points:
                _require(len(p) == 2, f"{prefix}.segments[{i}] points must be [x, y]")
        try:  # the geometry rules (gaps, zero lengths, radii) live in guide_diagram.path
            self.build()
        except ValueError as e:
            raise ValueError(f"{prefix}: {e}") from e

    def build(self):
        """The :class:`guide_diagram.path.Path` (validated there: gaps, lengths, radii)."""
        from guide_diagram import path as path_module

        segments = []
        for seg in self.segments:
            if isinstance(seg, Line):
                segments.append(path_module.Line(seg.start, seg.end))
            else:
                segments.append(
                    path_module.Arc(seg.center, seg.radius, seg.theta_start, seg.theta_end)
                )
        return path_module.Path(segments, speed=self.speed)


@dataclass
class ScriptedWrenchConfig:
    """A wrench (f_x, f_y, tau_z) in F_B [N, N m] applied from ``start`` to ``end`` [s]."""

    start: float = 12.0
    end: float = math.inf
    wrench_B: list[float] = field(default_factory=lambda: [-50.0, 0.0, 0.0])

    def validate(self, prefix: str = "scripted_wrench") -> None:
        _require(self.start >= 0, f"{prefix}.start must be >= 0 (got {self.start})")
        _require(self.end > self.start, f"{prefix}.end must be > start (got {self.end})")
        _require(len(self.wrench_B) == 3, f"{prefix}.wrench_B must have 3 entries")


@dataclass
class HumanEvent:
    """A scripted change of the user's walking, from ``start`` for ``duration`` [s].

    ``kind``: ``stop`` (the user stands still, then resumes: the study's stop at about
    20 s for 3 s), ``hold_back`` (the user walks at ``factor`` times the speed the pull
    asks for, e.g. hesitating) or ``pull_back`` (the user steps back, against the pull, at
    ``factor`` times the preferred speed: the robot is drawn behind its reference).
    """

    kind: str = "stop"
    start: float = 20.0
    duration: float = 3.0
    factor: float = 0.0

    def validate(self, prefix: str = "human.events") -> None:
        _require(self.kind in HUMAN_EVENT_KINDS,
                 f"{prefix}.kind must be one of {HUMAN_EVENT_KINDS} (got {self.kind!r})")
        _require(self.start >= 0, f"{prefix}.start must be >= 0 (got {self.start})")
        _positive(self.duration, f"{prefix}.duration")
        _require(0.0 <= self.factor <= 1.0, f"{prefix}.factor must be in [0, 1]")


@dataclass
class HumanParams:
    """The simulated user holding the grip (a planar walker, Sec. VI), SI units.

    The arm is a spring-damper between the grip and the user's hand; the user walks
    towards the pull they felt ``reaction_delay`` seconds ago at
    ``preferred_speed * tanh(|pull| / pull_reference)``, with the first-order response
    ``walk_time_constant``; a gait-frequency oscillation of ``oscillation_amplitude`` rides
    on the handle force while walking.

    ``stop_time_constant`` (0.1 s) is how firmly a user who stops, braced on both feet, holds
    their ground: a handle force f drags them at about f tau / m, 0.13 m/s under the ~100 N
    that stops the robot on a slope with doubled damping. With 0.2 s (first tried) 90 N
    dragged a 75 kg user along at 0.24 m/s, walking pace rather than standing, and the
    robot took up to 2.35 s to stop; with 0.05 s the hand force rose to 130 N and the
    robot, still pushed by the lagging low-passed estimate (eq. of Sec. V, 1 s time
    constant), rolled back at 0.11 m/s after stopping; 0.1 s rolls back at 0.08 m/s.
    """

    enabled: bool = True
    mass: float = 75.0
    preferred_speed: float = 0.9
    arm_stiffness: float = 350.0
    arm_damping: float = 250.0
    lateral_ratio: float = 0.3
    reaction_delay: float = 0.3
    pull_reference: float = 35.0
    walk_time_constant: float = 1.2
    stop_time_constant: float = 0.1
    hold_time_constant: float = 2.0
    gait_frequency: float = 1.8
    oscillation_amplitude: float = 3.0
    period: float = 0.005
    events: list[HumanEvent] = field(default_factory=list)

    def validate(self, prefix: str = "human") -> None:
        for name in ("mass", "preferred_speed", "arm_stiffness", "arm_damping",
                     "pull_reference", "walk_time_constant", "stop_time_constant",
                     "hold_time_constant",
                     "gait_frequency", "period"):
            _positive(getattr(self, name), f"{prefix}.{name}")
        _require(0.0 < self.lateral_ratio <= 1.0,
                 f"{prefix}.lateral_ratio must be in (0, 1] (got {self.lateral_ratio})")
        _require(self.reaction_delay >= 0,
                 f"{prefix}.reaction_delay must be >= 0 (got {self.reaction_delay})")
        _require(self.oscillation_amplitude >= 0,
                 f"{prefix}.oscillation_amplitude must be >= 0")
        for i, event in enumerate(self.events):
            event.validate(f"{prefix}.events[{i}]")


@dataclass
class SlopePoint:
    """One knot of a slope profile: slope ``phi`` [rad] at arc length ``s`` [m]."""

    s: float = 0.0
    phi: float = 0.0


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
    slope_source: str = "camera"
    slope_profile: list[SlopePoint] = field(default_factory=list)
    terrain: TerrainParams = field(default_factory=lambda: TerrainParams(layout="flat"))
    camera: CameraParams = field(default_factory=CameraParams)
    slope: SlopeParams = field(default_factory=SlopeParams)
    scripted_wrench: list[ScriptedWrenchConfig] = field(default_factory=list)
    human: HumanParams = field(default_factory=lambda: HumanParams(enabled=False))
    walk_command: list[float] = field(default_factory=list)
    walk_handle_force_W: list[float] = field(default_factory=list)

    def validate(self) -> None:
        _require(
            self.locomotion in LOCOMOTION_MODES,
            f"locomotion must be one of {LOCOMOTION_MODES} (got {self.locomotion!r})",
        )
        _require(
            self.slope_source in SLOPE_SOURCES,
            f"slope_source must be one of {SLOPE_SOURCES} (got {self.slope_source!r})",
        )
        for name in ("stiffness_policy", "damping_policy"):
            _require(
                getattr(self, name) in POLICIES,
                f"{name} must be one of {POLICIES} (got {getattr(self, name)!r})",
            )
        _positive(self.duration, "duration")
        _positive(self.control_period, "control_period")
        _require(self.seed >= 0, f"seed must be >= 0 (got {self.seed})")
        _require(len(self.start_pose) == 3, "start_pose must be [x, y, yaw]")
        self.path.validate()
        self.policy.validate()
        self.admittance.validate()
        self.tank.validate()
        self.observer.validate()
        self.human.validate()
        _require(len(self.walk_command) in (0, 3), "walk_command must be [] or [v_x, v_y, w_z]")
        _require(len(self.walk_handle_force_W) in (0, 3),
                 "walk_handle_force_W must be [] or [f_x, f_y, f_z]")
        if self.walk_command:
            _require(self.locomotion == "trot", "walk_command needs locomotion: trot")
        for name in ("terrain", "camera", "slope"):
            try:
                getattr(self, name).validate()
            except ValueError as e:
                raise ValueError(f"{name}.{e}") from e
        for i, w in enumerate(self.scripted_wrench):
            w.validate(f"scripted_wrench[{i}]")
        if self.slope_source == "profile":
            _require(len(self.slope_profile) > 0, "slope_profile must not be empty "
                     "when slope_source is 'profile'")
        knots = [p.s for p in self.slope_profile]
        _require(
            all(b > a for a, b in zip(knots, knots[1:], strict=False)),
            "slope_profile arc lengths s must be strictly increasing",
        )


SCENARIO_DIR = FilePath(__file__).parent / "scenarios"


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
