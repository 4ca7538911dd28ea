r"""Frequency response of the wrench-estimation chain: momentum observer, then low-pass.

The estimate the admittance sees (eq. 1) is the momentum observer (Sec. IV-D) followed by
the discrete low-pass of Sec. V. Three views of its response to the true external force,
which ``guide-dog analyze estimator`` writes to ``estimator.json`` and ``bode.png``:

**Analytic.** For a true wrench w the observer obeys :math:`\dot{\hat w} = K_o (w - \hat w)`
(differentiate its definition, :math:`\dot\mu = h + w`), a first-order low-pass per axis:

.. math::

    H_o(s) = \frac{K_o}{s + K_o}, \qquad f_{-3\,dB} = \frac{K_o}{2\pi}, \qquad
    t_{98\%} = \frac{-\ln 0.02}{K_o},

0.7958 Hz and 0.7824 s for :math:`K_o = 5` (the paper's "about 0.8 Hz" and "0.7824 s"). The
low-pass :math:`y_k = \alpha y_{k-1} + (1-\alpha) x_k` at period T has

.. math::

    H_f(z) = \frac{(1-\alpha)\, z}{z - \alpha}, \qquad
    \cos(2\pi f_{-3\,dB} T) = 1 - \frac{(1-\alpha)^2}{2\alpha},

0.1601 Hz for alpha = 0.99 at 100 Hz (the paper's "approximately 0.16 Hz"). The chain is the
product :math:`H_o H_f` (the filter samples the 1 kHz observer output at 100 Hz; below the
50 Hz Nyquist frequency of the filter the sampled cascade is the product), whose -3 dB point
(found numerically) lies just below the filter's, since the observer adds 3 % of attenuation
there.

**Linearised Drake blocks.** Drake's ``Linearize`` / ``FirstOrderTaylorApproximation`` need
the AutoDiffXd scalar type, which Python LeafSystems (``MomentumObserver``,
``DiscreteLowPass``) do not have. :func:`linearize_discrete_update` therefore takes the same
A, B, C, D by central differences of the system's own discrete update
(``EvalUniquePeriodicDiscreteUpdate``, :math:`x_{k+1} = f(x_k, u_k)`) and output,
:math:`y_k = g(x_k, u_k)`, at an operating point, and returns a Drake ``LinearSystem``. For
the observer the SISO map that matters is true external force -> estimate, which needs the
plant too: :func:`free_body_observer_diagram` puts the observer (no legs, h = m g) on a free
rigid body of the robot's mass, pushed at its CoM by a vector force input, in which case
:math:`\dot\mu = m g + F` holds exactly and the linearisation is the observer itself. The
low-pass is linearised alone. Their Bode responses come from
:func:`discrete_frequency_response`, the -3 dB points from :func:`minus_3db_frequency`.
Discrete effects: the observer's recursion :math:`\hat w_{k+1} = (1 - K_o dt) \hat w_k +
K_o dt\, w_k` puts its -3 dB point 0.25 % above :math:`K_o/2\pi` at 1 kHz; the low-pass's
state output adds one sample of delay to the paper's form (phase only).

**Simulated.** :func:`simulate_sweep` pushes a multisine force (Schroeder phases, components
on the grid of the fit window so they are orthogonal over it) at the handle grip of the
full plant: ``stand`` is the robot on flat ground held by the joint PD of the SAP plant
(every foot in stance), ``trot`` the walking controller with a zero velocity command, which
trots in place (the gait never stops, see ``guide_diagram.locomotion.controller``). The
momentum observer (default full leg dynamics, all legs) and the low-pass run as in the
closed loop; :func:`sweep_response` fits sines (plus offset and trend) to the filtered
estimate and to the true force in the heading frame over whole periods and returns the
complex gain per frequency; :func:`interpolate_bandwidth` finds the crossing of
:math:`|H| = 1/\sqrt 2` (the ratio to the analytic chain interpolated between the bracketing
frequencies, so that a sparse grid does not bias it; the plain log-log value is reported too).

Measured (``guide-dog analyze estimator``, full sweep, 15 frequencies 0.025-1.2 Hz, 4 N each,
80 s window): analytic 0.7958 Hz / 0.7824 s / 0.1600 Hz / chain 0.1541 Hz; linearised
0.7978 Hz (+0.25 %, the 1 kHz recursion) / 0.782 s / 0.1600 Hz / 0.1541 Hz; simulated chain
0.1529 Hz standing (-0.8 %) and 0.1523 Hz trotting in place (-1.2 %); simulated observer
alone 0.791 Hz. Why not exact: standing, the estimate is 0.4 % low at every frequency (a
static gain error of the reconstructed ground forces, not a dynamic effect: the ratio to the
analytic gain is flat from 0.025 to 1.2 Hz), which moves the -3 dB point by 0.8 %; the
phase lags the analytic chain by one low-pass sample (3.6 deg at 1 Hz), the state output of
the Drake block. Trotting, the gait's 2 Hz ripple lies on the fit grid but outside the
fitted frequencies, and the gain ratio wanders by 0.6 % (leg impacts and sway), 1.2 % in
bandwidth. The quick sweep (0.1, 0.2, 0.3 Hz, 10 s) gives 0.153 Hz standing.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue, Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    ExternallyAppliedSpatialForce_,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import (
    BasicVector,
    Context,
    Diagram,
    DiagramBuilder,
    DiscreteValues,
    InputPort,
    LeafSystem,
    OutputPort,
    System,
)
from pydrake.systems.primitives import ConstantVectorSource, LinearSystem, LogVectorOutput
from scipy.optimize import brentq

from guide_diagram.config import ObserverParams
from guide_diagram.observer import DiscreteLowPass

#: Values the paper states (Sec. V) [Hz, s, Hz].
PAPER_OBSERVER_BANDWIDTH_HZ = 0.8
PAPER_OBSERVER_SETTLING_98_S = 0.7824
PAPER_FILTER_BANDWIDTH_HZ = 0.16
#: Gain of a -3 dB point.
HALF_POWER_GAIN = 1.0 / math.sqrt(2.0)

# ---------------------------------------------------------------------------------------
# Analytic responses (pure functions).
# ---------------------------------------------------------------------------------------


def observer_response(f_hz: np.ndarray | float, gain: float) -> np.ndarray:
    """H_o(j 2 pi f) = K_o / (j 2 pi f + K_o) of the continuous observer (per axis)."""
    _check_positive(gain, "gain")
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    return gain / (s + gain)


def observer_bandwidth_hz(gain: float) -> float:
    """-3 dB frequency K_o / (2 pi) of the continuous observer [Hz]."""
    _check_positive(gain, "gain")
    return gain / (2.0 * math.pi)


def observer_settling_time_s(gain: float, fraction: float = 0.98) -> float:
    """Time for a step response 1 - e^{-K_o t} to reach ``fraction``: -ln(1 - fraction)/K_o [s]."""
    _check_positive(gain, "gain")
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"fraction must be in (0, 1) (got {fraction})")
    return -math.log(1.0 - fraction) / gain


def filter_response(f_hz: np.ndarray | float, alpha: float, period: float) -> np.ndarray:
    """H_f(e^{j 2 pi f T}) = (1 - alpha) z / (z - alpha) of y_k = alpha y_k-1 + (1-alpha) x_k."""
    if not 0.0 <= alpha < 1.0:
        raise ValueError(f"alpha must be in [0, 1) (got {alpha})")
    _check_positive(period, "period")
    z = np.exp(2j * np.pi * np.asarray(f_hz, dtype=float) * period)
    return (1.0 - alpha) * z / (z - alpha)


def filter_bandwidth_hz(alpha: float, period: float) -> float:
    r"""-3 dB frequency of y_k = alpha y_k-1 + (1-alpha) x_k at period T [Hz].

    :math:`|H_f|^2 = 1/2` gives :math:`\cos \omega T = 1 - (1-\alpha)^2 / (2\alpha)`, i.e.
    :math:`f = \arcsin\big((1-\alpha) / (2\sqrt\alpha)\big) / (\pi T)`, the same value as
    ``observer.low_pass_bandwidth_hz`` in a form that keeps full precision for alpha near 1
    (arccos near 1 loses half the digits).
    """
    if not 3.0 - 2.0 * math.sqrt(2.0) < alpha < 1.0:
        raise ValueError(f"alpha must be in (3 - 2 sqrt(2), 1) (got {alpha})")
    _check_positive(period, "period")
    return math.asin((1.0 - alpha) / (2.0 * math.sqrt(alpha))) / (math.pi * period)


def chain_response(f_hz: np.ndarray | float, params: ObserverParams) -> np.ndarray:
    """H_o H_f: observer with gain ``params.gain`` followed by the low-pass."""
    return observer_response(f_hz, params.gain) * filter_response(
        f_hz, params.filter_alpha, params.filter_period
    )


def minus_3db_frequency(
    response: Callable[[np.ndarray], np.ndarray],
    f_low: float = 1e-6,
    f_high: float = 50.0,
    reference_gain: float | None = None,
) -> float:
    """Frequency [Hz] where |response(f)| falls to reference_gain / sqrt(2).

    ``reference_gain`` defaults to |response(f_low)| (the DC gain for a low-pass). Brent's
    method on log f between ``f_low`` and ``f_high``; raises ValueError if the gain does not
    cross the level in between.
    """
    if not 0.0 < f_low < f_high:
        raise ValueError(f"need 0 < f_low < f_high (got {f_low}, {f_high})")
    ref = float(np.abs(response(np.array([f_low]))[0])) if reference_gain is None else float(
        reference_gain
    )
    level = ref * HALF_POWER_GAIN

    def excess(log_f: float) -> float:
        return float(np.abs(response(np.array([math.exp(log_f)]))[0])) - level

    lo, hi = math.log(f_low), math.log(f_high)
    if excess(lo) * excess(hi) > 0:
        raise ValueError(f"gain does not cross -3 dB between {f_low} and {f_high} Hz")
    return math.exp(brentq(excess, lo, hi, xtol=1e-12, rtol=1e-12))


def analytic_summary(params: ObserverParams | None = None) -> dict[str, float]:
    """The closed-form numbers of the module docstring for ``params`` (default the paper's)."""
    params = ObserverParams() if params is None else params
    params.validate()
    a = 1.0 - params.gain * params.period  # pole of the 1 kHz recursion
    return {
        "observer_bandwidth_hz": observer_bandwidth_hz(params.gain),
        "observer_settling_98_s": observer_settling_time_s(params.gain, 0.98),
        "observer_discrete_bandwidth_hz": filter_bandwidth_hz(a, params.period),
        "filter_bandwidth_hz": filter_bandwidth_hz(params.filter_alpha, params.filter_period),
        "filter_time_constant_s": -params.filter_period / math.log(params.filter_alpha),
        "chain_bandwidth_hz": minus_3db_frequency(lambda f: chain_response(f, params)),
    }


# ---------------------------------------------------------------------------------------
# Linearisation of Drake systems by central differences of their discrete update.
# ---------------------------------------------------------------------------------------


def _flatten(values: DiscreteValues) -> np.ndarray:
    return np.concatenate(
        [np.array(values.get_vector(i).CopyToVector()) for i in range(values.num_groups())]
    )


def _assign(context: Context, x: np.ndarray) -> None:
    state = context.get_mutable_discrete_state()
    start = 0
    for i in range(state.num_groups()):
        vector = state.get_mutable_vector(i)
        n = vector.size()
        vector.SetFromVector(x[start : start + n])
        start += n


def linearize_discrete_update(
    system: System,
    context: Context,
    input_port: InputPort,
    output_port: OutputPort,
    eps: float = 1e-6,
) -> LinearSystem:
    r"""A, B, C, D of :math:`x_{k+1} = f(x_k, u_k)`, :math:`y_k = g(x_k, u_k)` at the
    context's (x, u), by central differences; returned as a discrete Drake ``LinearSystem``
    with the system's update period.

    ``system`` must have a unique periodic discrete update (every discrete state updated at
    one period) and no continuous state; ``input_port`` must be fixed in ``context``. The
    step of state i is ``eps * max(1, |x_i|)``. Exact (to round-off) for systems that are
    linear in (x, u); otherwise the Jacobian at the operating point (the affine drift
    :math:`f(x_0, u_0) - x_0` is dropped, as in Drake's ``Linearize``).
    """
    attribute = system.GetUniquePeriodicDiscreteUpdateAttribute()
    if attribute is None:
        raise ValueError("system must have a unique periodic discrete update")
    if context.num_continuous_states() > 0:
        raise ValueError("system must have no continuous state")
    if not input_port.HasValue(context):
        raise ValueError(f"input port {input_port.get_name()!r} must be fixed in the context")
    period = attribute.period_sec()
    ctx = context.Clone()
    x0 = _flatten(ctx.get_discrete_state())
    u0 = np.array(input_port.Eval(ctx), dtype=float).copy()

    def evaluate(x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        _assign(ctx, x)
        input_port.FixValue(ctx, u)
        x_next = _flatten(system.EvalUniquePeriodicDiscreteUpdate(ctx))
        y = np.array(output_port.Eval(ctx), dtype=float).copy()
        return x_next, y

    nx, nu = x0.size, u0.size
    ny = np.asarray(output_port.Eval(ctx)).size
    A, B = np.zeros((nx, nx)), np.zeros((nx, nu))
    C, D = np.zeros((ny, nx)), np.zeros((ny, nu))
    for i in range(nx):
        h = eps * max(1.0, abs(x0[i]))
        dx = np.zeros(nx)
        dx[i] = h
        fp, gp = evaluate(x0 + dx, u0)
        fm, gm = evaluate(x0 - dx, u0)
        A[:, i] = (fp - fm) / (2 * h)
        C[:, i] = (gp - gm) / (2 * h)
    for j in range(nu):
        h = eps * max(1.0, abs(u0[j]))
        du = np.zeros(nu)
        du[j] = h
        fp, gp = evaluate(x0, u0 + du)
        fm, gm = evaluate(x0, u0 - du)
        B[:, j] = (fp - fm) / (2 * h)
        D[:, j] = (gp - gm) / (2 * h)
    return LinearSystem(A, B, C, D, period)


def discrete_frequency_response(
    system: LinearSystem, f_hz: np.ndarray | float, output: int = 0, input: int = 0
) -> np.ndarray:
    """C (z I - A)^{-1} B + D at z = e^{j 2 pi f T} for one input/output pair of a discrete
    ``LinearSystem`` (evaluated directly, so uncontrollable or unobservable modes such as the
    free body's momentum integrator do not spoil it; f must avoid z = 1 for those)."""
    T = system.time_period()
    if not T > 0:
        raise ValueError("system must be discrete (time_period > 0)")
    A, B, C, D = system.A(), system.B(), system.C(), system.D()
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    eye = np.eye(A.shape[0])
    out = np.empty(f.size, dtype=complex)
    for k, fk in enumerate(f):
        z = np.exp(2j * np.pi * fk * T)
        out[k] = C[output] @ np.linalg.solve(z * eye - A, B[:, input]) + D[output, input]
    return out


def discrete_step_settling_time(
    system: LinearSystem, fraction: float = 0.98, duration: float = 5.0, output: int = 0,
    input: int = 0,
) -> float:
    """Time [s] after which the unit-step response of the discrete ``system`` (from x = 0)
    stays within 1 - ``fraction`` of its final value (the value at ``duration``)."""
    T = system.time_period()
    A, B, C, D = system.A(), system.B()[:, input], system.C()[output], system.D()[output, input]
    n = int(round(duration / T))
    x = np.zeros(A.shape[0])
    y = np.empty(n + 1)
    for k in range(n + 1):
        y[k] = C @ x + D
        x = A @ x + B
    final = y[-1]
    outside = np.flatnonzero(np.abs(y - final) > (1.0 - fraction) * abs(final))
    return float((outside[-1] + 1) * T) if outside.size else 0.0


class _ForceAtCentreOfMass(LeafSystem):
    """Vector force (F_W) -> an externally applied spatial force at a body's CoM.

    @system
    name: ForceAtCentreOfMass
    input_ports:
    - force (3, N, F_W)
    output_ports:
    - spatial_forces (list of ExternallyAppliedSpatialForce)
    @endsystem
    """

    def __init__(self, body_index, p_BoBcm_B: np.ndarray) -> None:
        super().__init__()
        self._body_index = body_index
        self._p_BoBcm_B = np.asarray(p_BoBcm_B, dtype=float)
        self._force_port = self.DeclareVectorInputPort("force", 3)
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce_[float]()]),
            self._calc,
        )

    def _calc(self, context: Context, output: Value) -> None:
        applied = ExternallyAppliedSpatialForce_[float]()
        applied.body_index = self._body_index
        applied.p_BoBq_B = self._p_BoBcm_B
        applied.F_Bq_W = SpatialForce(np.zeros(3), self._force_port.Eval(context))
        output.set_value([applied])


@dataclass
class FreeBodyObserver:
    """The observer on a free body (see :func:`free_body_observer_diagram`)."""

    diagram: Diagram
    context: Context
    mass: float


def free_body_observer_diagram(
    params: ObserverParams | None = None, mass: float | None = None
) -> FreeBodyObserver:
    """MomentumObserver (no legs: h = m g) on a free rigid body pushed at its CoM.

    Diagram input ``force`` (3, F_W, N), output ``wrench`` (the observer's f_x, f_y, tau_z).
    The plant (discrete, the observer's period) uses unsampled output ports, so the
    observer's update at t_k reads x_k and the diagram's state is just (plant, observer).
    The returned context has the force fixed at zero and has been simulated for 5 ticks, so
    the observer is past its first (initialising) tick.
    """
    from guide_diagram.momentum_observer import MomentumObserver
    from guide_diagram.robot import mass_and_inertia_zz

    params = ObserverParams() if params is None else params
    params.validate()
    mass = mass_and_inertia_zz()[0] if mass is None else float(mass)
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(
        time_step=params.period, use_sampled_output_ports=False,
        discrete_contact_approximation="sap", contact_model="point",
    )
    plant, _ = AddMultibodyPlant(config, builder)
    body = plant.AddRigidBody("base", SpatialInertia.SolidBoxWithMass(mass, 0.8, 0.4, 0.25))
    plant.Finalize()
    push = builder.AddNamedSystem(
        "push", _ForceAtCentreOfMass(body.index(), body.default_com())
    )
    builder.Connect(push.get_output_port(), plant.get_applied_spatial_force_input_port())
    observer = builder.AddNamedSystem(
        "momentum_observer", MomentumObserver(plant, params, legs=(), foot_contact_offset=0.0)
    )
    builder.Connect(plant.get_state_output_port(), observer.GetInputPort("state"))
    torques = builder.AddNamedSystem("no_torques", ConstantVectorSource(np.zeros(0)))
    builder.Connect(torques.get_output_port(), observer.GetInputPort("joint_torques"))
    stance = builder.AddNamedSystem("no_stance", ConstantVectorSource(np.zeros(1)))
    builder.Connect(stance.get_output_port(), observer.GetInputPort("stance"))
    builder.ExportInput(push.GetInputPort("force"), "force")
    builder.ExportOutput(observer.GetOutputPort("wrench"), "wrench")
    diagram = builder.Build()
    diagram.set_name("free_body_observer")
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("force").FixValue(context, np.zeros(3))
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(5 * params.period)
    return FreeBodyObserver(diagram, simulator.get_mutable_context(), mass)


def linearized_observer(params: ObserverParams | None = None) -> LinearSystem:
    """SISO LinearSystem true force f_x (F_W, at the CoM) -> observer estimate f_x, 1 kHz."""
    rig = free_body_observer_diagram(params)
    full = linearize_discrete_update(
        rig.diagram, rig.context, rig.diagram.GetInputPort("force"),
        rig.diagram.GetOutputPort("wrench"),
    )
    return _siso(full, 0, 0)


def linearized_low_pass(params: ObserverParams | None = None) -> LinearSystem:
    """SISO LinearSystem raw -> filtered of the DiscreteLowPass block (at rest)."""
    params = ObserverParams() if params is None else params
    params.validate()
    low_pass = DiscreteLowPass(params.filter_alpha, params.filter_period, 1)
    context = low_pass.CreateDefaultContext()
    low_pass.GetInputPort("raw").FixValue(context, np.zeros(1))
    return linearize_discrete_update(
        low_pass, context, low_pass.GetInputPort("raw"), low_pass.GetOutputPort("filtered")
    )


def _siso(system: LinearSystem, output: int, input: int) -> LinearSystem:
    return LinearSystem(
        system.A(), system.B()[:, [input]], system.C()[[output], :],
        system.D()[[output]][:, [input]], system.time_period(),
    )


def linearized_summary(params: ObserverParams | None = None) -> dict[str, float]:
    """-3 dB points and settling of the linearised blocks, and their product (the chain)."""
    params = ObserverParams() if params is None else params
    obs = linearized_observer(params)
    lp = linearized_low_pass(params)

    def obs_fn(f):
        return discrete_frequency_response(obs, f)

    def lp_fn(f):
        return discrete_frequency_response(lp, f)

    return {
        "linearized_observer_dc_gain": float(np.abs(obs_fn(np.array([1e-6]))[0])),
        "linearized_observer_bandwidth_hz": minus_3db_frequency(obs_fn, f_high=400.0),
        "linearized_observer_settling_98_s": discrete_step_settling_time(obs),
        "linearized_filter_bandwidth_hz": minus_3db_frequency(lp_fn, f_high=49.0),
        "linearized_chain_bandwidth_hz": minus_3db_frequency(
            lambda f: obs_fn(f) * lp_fn(f), f_high=49.0
        ),
        "linearized_observer_states": int(obs.A().shape[0]),
        "linearized_filter_pole": float(lp.A()[0, 0]),
        "linearized_filter_input_gain": float(lp.B()[0, 0]),
    }


# ---------------------------------------------------------------------------------------
# Simulated sine sweep on the robot.
# ---------------------------------------------------------------------------------------


def schroeder_phases(n: int) -> np.ndarray:
    """Schroeder phases -pi i (i - 1) / n (i = 1..n): a low crest factor for equal amplitudes."""
    i = np.arange(1, n + 1)
    return -np.pi * i * (i - 1) / n


class MultisineForce(LeafSystem):
    r"""A multisine force along a fixed direction in F_W, on from ``t_on``.

    .. math::

        F(t) = d \sum_i a_i \sin\big(2\pi f_i (t - t_{on}) + \varphi_i\big), \quad t \ge t_{on}

    and zero before.

    @system
    name: MultisineForce
    output_ports:
    - force (3, N, F_W)
    @endsystem

    The output depends on the context time only (simulated time).
    """

    def __init__(
        self,
        frequencies: Sequence[float],
        amplitudes: Sequence[float],
        phases: Sequence[float],
        direction: Sequence[float] = (1.0, 0.0, 0.0),
        t_on: float = 0.0,
    ) -> None:
        super().__init__()
        self._f = np.asarray(frequencies, dtype=float)
        self._a = np.asarray(amplitudes, dtype=float)
        self._phi = np.asarray(phases, dtype=float)
        if not (self._f.shape == self._a.shape == self._phi.shape) or self._f.ndim != 1:
            raise ValueError("frequencies, amplitudes and phases must be 1-D of equal length")
        d = np.asarray(direction, dtype=float)
        if d.shape != (3,) or not np.linalg.norm(d) > 0:
            raise ValueError(f"direction must be a non-zero 3-vector (got {direction})")
        self._d = d / np.linalg.norm(d)
        self._t_on = float(t_on)
        self.DeclareVectorOutputPort(
            "force", 3, self._calc, prerequisites_of_calc={self.time_ticket()}
        )

    def value(self, t: float) -> np.ndarray:
        """F(t) [N, F_W]."""
        if t < self._t_on:
            return np.zeros(3)
        tau = t - self._t_on
        return self._d * float(np.sum(self._a * np.sin(2 * np.pi * self._f * tau + self._phi)))

    def _calc(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.value(context.get_time()))


@dataclass
class SweepConfig:
    """A multisine sweep: components n_i / window [Hz] (whole periods in the fit window).

    Attributes:
        harmonics: the integers n_i; f_i = n_i / window.
        window: fit window [s], starting ``t_on + settle``.
        amplitude: amplitude of each component [N].
        t_on: force start [s] (the robot settles on its feet before).
        settle: time from ``t_on`` to the window, for the chain's transient (tau ~ 1 s) [s].
        mode: ``stand`` (joint PD, all feet in stance) or ``trot`` (trot in place).
        direction: force direction in F_W (x: along the heading at yaw 0).
    """

    harmonics: list[int] = field(default_factory=lambda: [2, 4, 6, 8, 10, 12, 14, 16, 20, 24,
                                                          32, 48, 64, 80, 96])
    window: float = 80.0
    amplitude: float = 4.0
    t_on: float = 1.0
    settle: float = 6.0
    mode: str = "stand"
    direction: list[float] = field(default_factory=lambda: [1.0, 0.0, 0.0])

    def validate(self) -> None:
        if self.mode not in ("stand", "trot"):
            raise ValueError(f"mode must be 'stand' or 'trot' (got {self.mode!r})")
        if not self.harmonics or any(int(n) != n or n < 1 for n in self.harmonics):
            raise ValueError(f"harmonics must be positive integers (got {self.harmonics})")
        if len(set(self.harmonics)) != len(self.harmonics):
            raise ValueError("harmonics must be distinct")
        for name in ("window", "amplitude", "t_on", "settle"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"{name} must be finite and >= 0 (got {getattr(self, name)})")
        if not self.window > 0 or not self.amplitude > 0:
            raise ValueError("window and amplitude must be > 0")

    @property
    def frequencies(self) -> np.ndarray:
        return np.asarray(sorted(self.harmonics), dtype=float) / self.window

    @property
    def duration(self) -> float:
        return self.t_on + self.settle + self.window


def quick_sweep(mode: str = "stand") -> SweepConfig:
    """A short sweep for tests and notebooks: 0.1, 0.2, 0.3 Hz over a 10 s window (13.5 s)."""
    return SweepConfig(harmonics=[1, 2, 3], window=10.0, amplitude=6.0, t_on=0.5, settle=3.0,
                       mode=mode)


def full_sweep(mode: str = "stand") -> SweepConfig:
    """The default sweep: 0.025-1.2 Hz (15 components) over an 80 s window."""
    return SweepConfig(mode=mode)


def simulate_sweep(
    config: SweepConfig, params: ObserverParams | None = None
) -> dict[str, np.ndarray]:
    """Runs the sweep on the full plant; logs at 100 Hz.

    Returns ``t``, ``force_W`` (N×3, applied at the grip), ``yaw`` (N, base, ground truth
    for the comparison only), ``w_raw`` and ``w_hat`` (N×3, observer and filtered, heading
    frame at O_B), ``z_B`` (N, base height).
    """
    from guide_diagram import robot
    from guide_diagram.handle_force import HandleForce
    from guide_diagram.momentum_observer import MomentumObserver
    from guide_diagram.walking import add_walking_robot, planar_logs

    config.validate()
    params = ObserverParams() if params is None else params
    params.validate()
    builder = DiagramBuilder()
    if config.mode == "stand":
        plant, _, model = robot.add_standing_plant(builder, kp=400.0, kd=10.0)
        torques = plant.get_net_actuation_output_port(model)
        stance = builder.AddNamedSystem(
            "all_stance", ConstantVectorSource(np.ones(4))
        ).get_output_port()
        applied = plant.get_applied_spatial_force_input_port()
    else:
        walking = add_walking_robot(builder)
        plant, model = walking.plant, walking.model
        command = builder.AddNamedSystem("zero_command", ConstantVectorSource(np.zeros(3)))
        builder.Connect(command.get_output_port(), walking.velocity_command)
        torques, stance = walking.joint_torques, walking.stance
        applied = walking.applied_spatial_force
    f = config.frequencies
    source = builder.AddNamedSystem("multisine", MultisineForce(
        f, np.full(f.size, config.amplitude), schroeder_phases(f.size), config.direction,
        config.t_on,
    ))
    handle = builder.AddNamedSystem("handle_force", HandleForce(plant, model))
    builder.Connect(source.get_output_port(), handle.GetInputPort("force"))
    builder.Connect(handle.GetOutputPort("spatial_forces"), applied)
    observer = builder.AddNamedSystem("momentum_observer", MomentumObserver(plant, params))
    builder.Connect(plant.get_state_output_port(), observer.GetInputPort("state"))
    builder.Connect(torques, observer.GetInputPort("joint_torques"))
    builder.Connect(stance, observer.GetInputPort("stance"))
    low_pass = builder.AddNamedSystem(
        "wrench_low_pass", DiscreteLowPass(params.filter_alpha, params.filter_period, 3)
    )
    builder.Connect(observer.GetOutputPort("wrench"), low_pass.GetInputPort("raw"))
    period = 0.01
    loggers = {
        "force_W": LogVectorOutput(source.get_output_port(), builder, period),
        "w_raw": LogVectorOutput(observer.GetOutputPort("wrench"), builder, period),
        "w_hat": LogVectorOutput(low_pass.GetOutputPort("filtered"), builder, period),
        "x": LogVectorOutput(plant.get_state_output_port(), builder, period),
    }
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(config.duration)
    context = simulator.get_context()
    out = {key: log.FindLog(context).data() for key, log in loggers.items()}
    t = loggers["x"].FindLog(context).sample_times()
    planar = planar_logs(t, out.pop("x"), plant.num_positions())
    return {
        "t": t,
        "force_W": out["force_W"].T.copy(),
        "w_raw": out["w_raw"].T.copy(),
        "w_hat": out["w_hat"].T.copy(),
        "yaw": planar["p_B"][:, 2].copy(),
        "z_B": planar["z_B"],
    }


def fit_sines(t: np.ndarray, y: np.ndarray, frequencies: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares complex amplitudes C_i with y ~ c0 + c1 t + sum Re(C_i e^{j 2 pi f_i t}).

    Returns (C, relative rms residual). An offset and a linear trend are fitted too (the
    observer's small bias and any slow drift of the stance).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    tc = t - t.mean()
    cols = [np.ones_like(t), tc / max(np.ptp(t), 1e-12)]
    for fi in frequencies:
        w = 2 * np.pi * fi
        cols += [np.cos(w * t), np.sin(w * t)]
    X = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    c, s = coef[2::2], coef[3::2]
    resid = y - X @ coef
    scale = np.sqrt(np.mean((y - y.mean()) ** 2))
    return c - 1j * s, float(np.sqrt(np.mean(resid**2)) / scale) if scale > 0 else 0.0


def sweep_response(logs: dict[str, np.ndarray], config: SweepConfig) -> dict[str, np.ndarray]:
    """Complex gains of w_hat (filtered) and w_raw (observer) f_x against the true force.

    The true force is the applied force expressed in the heading frame of the base (the
    frame of w_hat). Fitted over [t_on + settle, t_on + settle + window).
    """
    t = logs["t"]
    start = config.t_on + config.settle
    mask = (t >= start - 1e-9) & (t < start + config.window - 1e-9)
    if mask.sum() < 10:
        raise ValueError("logs do not cover the fit window")
    yaw = logs["yaw"][mask]
    F = logs["force_W"][mask]
    true_x = np.cos(yaw) * F[:, 0] + np.sin(yaw) * F[:, 1]
    f = config.frequencies
    C_true, _ = fit_sines(t[mask], true_x, f)
    C_hat, res_hat = fit_sines(t[mask], logs["w_hat"][mask, 0], f)
    C_raw, res_raw = fit_sines(t[mask], logs["w_raw"][mask, 0], f)
    return {
        "frequencies_hz": f,
        "chain": C_hat / C_true,
        "observer": C_raw / C_true,
        "residual_chain": res_hat,
        "residual_observer": res_raw,
    }


def interpolate_bandwidth(
    frequencies: np.ndarray,
    gains: np.ndarray,
    reference: Callable[[np.ndarray], np.ndarray] | None = None,
) -> float | None:
    """First crossing of |H| = 1/sqrt(2) from above between measured frequencies.

    Without ``reference``: log |H| interpolated linearly in log f between the two
    bracketing frequencies. With ``reference`` (a model response, e.g. the analytic chain):
    the *ratio* |H| / |reference| is interpolated that way and the crossing of
    |reference(f)| * ratio(f) is solved for, so a sparse grid follows the model's shape
    between the points while the measured points set the level (on a dense grid both agree).
    None when the measured gains do not bracket the crossing.
    """
    f = np.asarray(frequencies, dtype=float)
    g = np.abs(np.asarray(gains))
    order = np.argsort(f)
    f, g = f[order], g[order]
    below = np.flatnonzero(g < HALF_POWER_GAIN)
    if below.size == 0 or below[0] == 0:
        return None
    i = below[0]
    x0, x1 = math.log(f[i - 1]), math.log(f[i])
    if reference is None:
        y0, y1 = math.log(g[i - 1]), math.log(g[i])
        return float(math.exp(x0 + (math.log(HALF_POWER_GAIN) - y0) * (x1 - x0) / (y1 - y0)))
    r0, r1 = (math.log(g[j] / abs(complex(reference(np.array([f[j]]))[0]))) for j in (i - 1, i))

    def excess(x: float) -> float:
        ratio = r0 + (r1 - r0) * (x - x0) / (x1 - x0)
        model = abs(complex(reference(np.array([math.exp(x)]))[0]))
        return math.log(model) + ratio - math.log(HALF_POWER_GAIN)

    return float(math.exp(brentq(excess, x0, x1, xtol=1e-12)))


# ---------------------------------------------------------------------------------------
# The report: estimator.json and bode.png.
# ---------------------------------------------------------------------------------------


def _relative_error(value: float | None, reference: float) -> float | None:
    return None if value is None else float(value / reference - 1.0)


def sweep_summary(config: SweepConfig, params: ObserverParams) -> dict:
    """Simulates ``config`` and returns its per-frequency gains, phases and bandwidths."""
    logs = simulate_sweep(config, params)
    resp = sweep_response(logs, config)
    f = resp["frequencies_hz"]
    analytic = chain_response(f, params)
    return {
        "config": asdict(config),
        "frequencies_hz": f.tolist(),
        "chain_gain": np.abs(resp["chain"]).tolist(),
        "chain_phase_deg": np.degrees(np.angle(resp["chain"])).tolist(),
        "observer_gain": np.abs(resp["observer"]).tolist(),
        "observer_phase_deg": np.degrees(np.angle(resp["observer"])).tolist(),
        "analytic_chain_gain": np.abs(analytic).tolist(),
        "analytic_chain_phase_deg": np.degrees(np.angle(analytic)).tolist(),
        "chain_gain_error_max": float(np.max(np.abs(np.abs(resp["chain"]) / np.abs(analytic)
                                                    - 1.0))),
        "chain_bandwidth_hz": interpolate_bandwidth(
            f, resp["chain"], lambda x: chain_response(x, params)
        ),
        "chain_bandwidth_loglog_hz": interpolate_bandwidth(f, resp["chain"]),
        "observer_bandwidth_hz": interpolate_bandwidth(
            f, resp["observer"], lambda x: observer_response(x, params.gain)
        ),
        "fit_residual_chain": resp["residual_chain"],
        "fit_residual_observer": resp["residual_observer"],
        "min_base_height_m": float(np.min(logs["z_B"])),
    }


def analyze_estimator(
    out_dir: str | Path | None = None,
    quick: bool = False,
    params: ObserverParams | None = None,
    modes: Sequence[str] | None = None,
) -> dict:
    """Analytic, linearised and simulated responses; writes estimator.json and bode.png.

    Args:
        out_dir: where to write (nothing written when None).
        quick: :func:`quick_sweep` instead of :func:`full_sweep`.
        params: observer parameters (default the paper's).
        modes: sweeps to simulate; default ``("stand",)`` when quick, else
            ``("stand", "trot")``. ``simulated_chain_bandwidth_hz`` is the standing one.
    """
    params = ObserverParams() if params is None else params
    params.validate()
    modes = (("stand",) if quick else ("stand", "trot")) if modes is None else tuple(modes)
    result: dict = {
        "paper": {
            "observer_bandwidth_hz": PAPER_OBSERVER_BANDWIDTH_HZ,
            "observer_settling_98_s": PAPER_OBSERVER_SETTLING_98_S,
            "filter_bandwidth_hz": PAPER_FILTER_BANDWIDTH_HZ,
        },
        "params": asdict(params),
        "quick": bool(quick),
    }
    result.update(analytic_summary(params))
    result.update(linearized_summary(params))
    for key in ("observer", "filter", "chain"):
        result[f"linearized_{key}_bandwidth_error"] = _relative_error(
            result[f"linearized_{key}_bandwidth_hz"], result[f"{key}_bandwidth_hz"]
        )
    result["sweeps"] = {}
    for mode in modes:
        config = quick_sweep(mode) if quick else full_sweep(mode)
        result["sweeps"][mode] = sweep_summary(config, params)
    stand = result["sweeps"].get("stand")
    result["simulated_chain_bandwidth_hz"] = stand["chain_bandwidth_hz"] if stand else None
    result["simulated_chain_bandwidth_error"] = _relative_error(
        result["simulated_chain_bandwidth_hz"], result["chain_bandwidth_hz"]
    )
    if "trot" in result["sweeps"]:
        trot = result["sweeps"]["trot"]["chain_bandwidth_hz"]
        result["simulated_chain_bandwidth_trot_hz"] = trot
        result["simulated_chain_bandwidth_trot_error"] = _relative_error(
            trot, result["chain_bandwidth_hz"]
        )
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "estimator.json").write_text(json.dumps(result, indent=2, sort_keys=True) + "\n")
        plot_bode(result, out / "bode.png", params)
    return result


def plot_bode(result: dict, path: str | Path, params: ObserverParams | None = None) -> None:
    """Bode magnitude and phase: analytic curves, linearised blocks, simulated points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = ObserverParams() if params is None else params
    f = np.logspace(-2.5, 1.0, 400)
    obs, filt = observer_response(f, params.gain), filter_response(
        f, params.filter_alpha, params.filter_period
    )
    lin_obs = discrete_frequency_response(linearized_observer(params), f)
    lin_lp = discrete_frequency_response(linearized_low_pass(params), f)
    fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(7.5, 7), sharex=True)
    curves = [
        ("observer $K_o/(s+K_o)$", obs, "C0", "-"),
        ("low-pass", filt, "C1", "-"),
        ("chain", obs * filt, "C2", "-"),
        ("linearised observer", lin_obs, "C0", ":"),
        ("linearised low-pass", lin_lp, "C1", ":"),
        ("linearised chain", lin_obs * lin_lp, "C2", ":"),
    ]
    for label, h, color, style in curves:
        ax_m.semilogx(f, 20 * np.log10(np.abs(h)), style, color=color, label=label, lw=1.5)
        ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(h))), style, color=color, lw=1.5)
    markers = {"stand": ("o", "k", 8), "trot": ("s", "C3", 4)}
    for mode, sweep in result.get("sweeps", {}).items():
        marker, color, size = markers.get(mode, ("^", "C4", 5))
        fs = np.asarray(sweep["frequencies_hz"])
        style = {"color": color, "ls": "none", "ms": size}
        ax_m.semilogx(fs, 20 * np.log10(sweep["chain_gain"]), marker, **style,
                      label=f"simulated chain ({mode})")
        ax_m.semilogx(fs, 20 * np.log10(sweep["observer_gain"]), marker, **style, mfc="none",
                      label=f"simulated observer ({mode})")
        ax_p.semilogx(fs, sweep["chain_phase_deg"], marker, **style)
        ax_p.semilogx(fs, sweep["observer_phase_deg"], marker, **style, mfc="none")
    ax_m.axhline(20 * math.log10(HALF_POWER_GAIN), color="gray", lw=0.8, ls="--")
    for key, color in (("observer_bandwidth_hz", "C0"), ("filter_bandwidth_hz", "C1"),
                       ("chain_bandwidth_hz", "C2")):
        for ax in (ax_m, ax_p):
            ax.axvline(result[key], color=color, lw=0.8, ls="--")
    ax_m.set_ylim(-30, 3)
    ax_m.set_ylabel("gain [dB]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_ylim(-200, 10)
    ax_p.set_xlabel("frequency [Hz]")
    ax_m.legend(fontsize=7, loc="lower left", ncol=2)
    sim = result.get("simulated_chain_bandwidth_hz")
    ax_m.set_title(
        f"estimator chain: observer {result['observer_bandwidth_hz']:.3f} Hz, low-pass "
        f"{result['filter_bandwidth_hz']:.3f} Hz, chain {result['chain_bandwidth_hz']:.3f} Hz"
        + (f", simulated {sim:.3f} Hz" if sim else ""), fontsize=9,
    )
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _check_positive(value: float, name: str) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0 (got {value})")


__all__ = [
    "FreeBodyObserver",
    "MultisineForce",
    "SweepConfig",
    "analytic_summary",
    "analyze_estimator",
    "chain_response",
    "discrete_frequency_response",
    "discrete_step_settling_time",
    "filter_bandwidth_hz",
    "filter_response",
    "fit_sines",
    "free_body_observer_diagram",
    "full_sweep",
    "interpolate_bandwidth",
    "linearize_discrete_update",
    "linearized_low_pass",
    "linearized_observer",
    "linearized_summary",
    "minus_3db_frequency",
    "observer_bandwidth_hz",
    "observer_response",
    "observer_settling_time_s",
    "plot_bode",
    "quick_sweep",
    "schroeder_phases",
    "simulate_sweep",
    "sweep_response",
    "sweep_summary",
]
