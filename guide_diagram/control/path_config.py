"""The path reference's parameters as a scenario gives them: segments and speed (Sec. IV-C).

``Line`` and ``Arc`` here are the YAML forms (``!Line {start: [x, y], end: [x, y]}``,
``!Arc {center, radius, theta_start, theta_end}``) that :meth:`PathConfig.build` turns into
the geometry of :mod:`guide_diagram.control.path` (which checks gaps, lengths and radii).
"""


from dataclasses import dataclass, field
from typing import Union

from guide_diagram.control import path as path_module
from guide_diagram.validation import finite, finite_vector, positive, require

#: Fastest path speed a scenario may ask for [m/s] (people walk at 1.2-1.5 m/s).
MAX_SPEED = 2.0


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

    def __post_init__(self) -> None:
        self.validate()

    def validate(self, prefix: str = "path") -> None:
        positive(self.speed, f"{prefix}.speed")
        require(self.speed <= MAX_SPEED,
                f"{prefix}.speed must be <= {MAX_SPEED} m/s, a brisk walk (got {self.speed})")
        require(len(self.segments) > 0, f"{prefix}.segments must not be empty")
        for i, seg in enumerate(self.segments):
            name = f"{prefix}.segments[{i}]"
            if isinstance(seg, Line):
                finite_vector(seg.start, f"{name}.start", 2)
                finite_vector(seg.end, f"{name}.end", 2)
            else:
                finite_vector(seg.center, f"{name}.center", 2)
                for key in ("radius", "theta_start", "theta_end"):
                    finite(getattr(seg, key), f"{name}.{key}")
        try:  # the geometry rules (gaps, zero lengths, radii) live in guide_diagram.control.path
            self.build()
        except ValueError as e:
            raise ValueError(f"{prefix}: {e}") from e

    def build(self):
        """The :class:`guide_diagram.control.path.Path` (validated there: gaps, lengths, radii)."""
        segments = []
        for seg in self.segments:
            if isinstance(seg, Line):
                segments.append(path_module.Line(seg.start, seg.end))
            else:
                segments.append(
                    path_module.Arc(seg.center, seg.radius, seg.theta_start, seg.theta_end)
                )
        return path_module.Path(segments, speed=self.speed)

