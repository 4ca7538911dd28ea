"""What a stereo depth camera really returns: noise, quantisation and missing pixels.

The front camera of the guide dog is an Intel RealSense D435 class active-stereo camera
(:mod:`guide_diagram.robot.camera`). :class:`DepthSenses` sits between the rendered
(exact) depth image and ``DepthImageToPointCloud`` and turns it into what such a camera
delivers. Each effect and its source:

* **Depth noise**, growing with the square of the depth (stereo: the disparity error is
  about constant in pixels, and z = f b / d gives sigma_z = z^2 sigma_d / (f b); Intel,
  "Tuning depth cameras for best performance", D400 white paper, eq. 1):
  sigma(z) = ``rms_at_2m`` * 2 m * (z / 2 m)^2, i.e. ``rms_at_2m`` is the relative RMS
  error at 2 m. Default 0.02: the D435 datasheet's bound ("depth RMS error < 2 % at 2 m",
  Intel RealSense D400 Series Product Family Datasheet, rev. 0.x, Table "Depth quality
  specification"), not the better figure the white paper's formula gives for a well
  textured scene (about 0.7 % at 2 m with a subpixel RMS of 0.08, 50 mm baseline,
  848 px at 87 deg). Independent from pixel to pixel (a real camera's is correlated
  over the matching window; at our 160 x 120 one pixel spans about 5 x 4 native ones).
* **Quantisation** to ``quantization`` metres (default 0.001: the D435's default depth
  unit, z16 images with a depth scale of 1 mm), after the noise.
* **Missing pixels at grazing incidence**: stereo matching fails where the surface is
  seen at a grazing angle (the texture is foreshortened to nothing); a pixel whose angle
  between the viewing ray and the surface normal exceeds ``max_incidence`` (default
  75 deg) is returned invalid (0), as a D435 does on far floor (the white paper:
  "depth at very oblique angles is invalidated"; 75 deg is our reading of where the
  fill rate falls off; the issue's class figure).
* **Missing pixels at depth edges**: pixels next to a depth discontinuity (a relative
  jump to a 4-neighbour larger than ``edge_jump``, default 0.05, or a neighbour with no
  depth) are invalid: the D435's left-right consistency check and its "edge" occlusion
  band drop them (the white paper, "invalid depth band"). 0.05 is about where the
  incidence rule already drops a plane (a jump of about pixel pitch x tan(incidence),
  3 % at 75 deg at this resolution), so the rule catches real edges only.

The normals and edges are computed from the rendered (exact) depth, the geometry the
camera looks at; the noise is then drawn from a generator seeded with (seed, time in
microseconds): a frame's noise depends on the seed and the frame time only (no state,
reproducible, different from frame to frame). Invalid pixels use 0 (Drake's "too close"
value, which ``DepthImageToPointCloud`` turns into non-finite points). ``enabled: false``
hands the exact rendered depth through (no system is added).
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem
from pydrake.systems.sensors import CameraInfo, ImageDepth32F

from guide_diagram.validation import in_range, non_negative, require


@dataclass
class DepthSensesParams:
    """A RealSense D435 class depth stream (sources in the module docstring).

    Attributes:
        enabled: apply the model (True by default); False: the exact rendered depth.
        rms_at_2m: relative RMS depth error at 2 m (0.02 = 2 %, the datasheet bound);
            sigma grows with z^2.
        quantization: depth unit (m); 0 disables the rounding.
        max_incidence: largest angle between viewing ray and surface normal that still
            gives depth (rad); pi/2 disables the rule.
        edge_jump: relative depth jump to a neighbour that marks a depth edge (invalid);
            0 disables the rule.
    """

    enabled: bool = True
    rms_at_2m: float = 0.02
    quantization: float = 0.001
    max_incidence: float = math.radians(75.0)
    edge_jump: float = 0.05

    def __post_init__(self) -> None:
        self.validate()

    def validate(self, prefix: str = "senses.depth") -> None:
        require(isinstance(self.enabled, bool), f"{prefix}.enabled must be true or false")
        in_range(self.rms_at_2m, 0.0, 0.5, f"{prefix}.rms_at_2m")
        in_range(self.quantization, 0.0, 0.1, f"{prefix}.quantization", " m")
        finite_angle = self.max_incidence
        in_range(finite_angle, 0.0, math.pi / 2, f"{prefix}.max_incidence", " rad")
        non_negative(self.edge_jump, f"{prefix}.edge_jump")

    def sigma(self, z: np.ndarray | float) -> np.ndarray | float:
        """RMS depth error (m) at depth ``z`` (m)."""
        return self.rms_at_2m * 2.0 * (np.asarray(z) / 2.0) ** 2


def valid_mask(z: np.ndarray, info: CameraInfo, params: DepthSensesParams) -> np.ndarray:
    """Pixels of the exact depth image ``z`` (H x W, m) a stereo camera returns depth for.

    Invalid: no rendered depth (0 or inf), grazing incidence (> ``max_incidence``), next
    to a depth edge (relative jump > ``edge_jump`` or a neighbour without depth).
    """
    z = np.asarray(z, float)
    has_depth = np.isfinite(z) & (z > 0.0)
    ok = has_depth.copy()
    zz = np.where(has_depth, z, np.nan)
    if params.edge_jump > 0.0:
        for axis in (0, 1):
            for shift in (1, -1):
                nb = np.roll(zz, shift, axis=axis)
                # np.roll wraps around: the image border has no neighbour there.
                edge = slice(0, 1) if shift == 1 else slice(-1, None)
                if axis == 0:
                    nb[edge, :] = zz[edge, :]
                else:
                    nb[:, edge] = zz[:, edge]
                with np.errstate(invalid="ignore"):
                    jump = np.abs(nb - zz) > params.edge_jump * zz
                ok &= ~(jump | np.isnan(nb))
    if params.max_incidence < math.pi / 2:
        h, w = z.shape
        u = (np.arange(w) - info.center_x()) / info.focal_x()
        v = (np.arange(h) - info.center_y()) / info.focal_y()
        U, V = np.meshgrid(u, v)
        P = np.stack([U * zz, V * zz, zz], axis=-1)  # camera frame points (m)
        du = np.gradient(P, axis=1)
        dv = np.gradient(P, axis=0)
        n = np.cross(du, dv)
        ray = np.stack([U, V, np.ones_like(U)], axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos_inc = np.abs(np.sum(n * ray, axis=-1)) / (
                np.linalg.norm(n, axis=-1) * np.linalg.norm(ray, axis=-1))
            ok &= cos_inc >= math.cos(params.max_incidence)
    return ok


def sense_depth(
    z: np.ndarray, info: CameraInfo, params: DepthSensesParams, rng: np.random.Generator
) -> np.ndarray:
    """The camera's depth image (float32, 0 = invalid) for the exact depth ``z`` (H x W)."""
    z = np.asarray(z, np.float32)
    ok = valid_mask(z, info, params)
    z_ok = np.where(ok, z, np.float32(0.0))
    noisy = z_ok + params.sigma(z_ok).astype(np.float32) * rng.standard_normal(
        z.shape, np.float32)
    if params.quantization > 0.0:
        q = np.float32(params.quantization)
        noisy = np.round(noisy / q) * q
    return np.where(ok & (noisy > 0.0), noisy, np.float32(0.0)).astype(np.float32)


class DepthSenses(LeafSystem):
    """The depth camera's senses between the rendered depth and the point cloud.

    .. pydrake_system::

        name: DepthSenses
        input_ports:
        - depth_image
        output_ports:
        - noisy_depth_image

    :func:`sense_depth` with a generator seeded from (``seed``, time in microseconds).
    The output is computed when evaluated, i.e. at the consumer's rate (the slope
    estimator's 10 Hz).
    """

    def __init__(self, info: CameraInfo, params: DepthSensesParams, seed: int = 0) -> None:
        super().__init__()
        params.validate()
        self._info, self._params, self._seed = info, params, int(seed)
        width, height = info.width(), info.height()
        self._depth_port = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(width, height))
        )
        self.DeclareAbstractOutputPort(
            "noisy_depth_image",
            lambda: AbstractValue.Make(ImageDepth32F(width, height)),
            self._calc,
            prerequisites_of_calc={self._depth_port.ticket(), self.time_ticket()},
        )

    def _calc(self, context: Context, output: AbstractValue) -> None:
        z = self._depth_port.Eval(context).data[:, :, 0]
        rng = np.random.default_rng((self._seed, round(context.get_time() * 1e6)))
        noisy = sense_depth(z, self._info, self._params, rng)
        output.get_mutable_value().mutable_data[:, :, 0] = noisy
