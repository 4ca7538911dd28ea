r"""Passivity ledger of a run (paper Sec. IV-B): storage (eq. 7), tank (eq. 5), port powers.

The ledger is computed from a run's logs (100 Hz, the keys of
:data:`guide_diagram.log_format.CLOSED_LOOP_KEYS`) and its summary (the admittance
parameters and ``tank_enabled``); :mod:`guide_diagram.analysis.passivity_report` reads a
run folder and writes ``passivity.json`` and ``passivity.png``.

Storage and ports
-----------------
With :math:`e_p = p_C - p_R` (yaw wrapped), :math:`e_v = \dot p_C - \dot p_R`,
:math:`M = diag(m, m, I_{zz})`, :math:`K = diag(c_k k_N, c_k k_N, k_\psi)`,
:math:`D = diag(c_d d_N, c_d d_N, d_\psi)`, the storage of eq. 7 is
:math:`V = \tfrac12 e_v^T M e_v + \tfrac12 e_p^T K e_p`, and the admittance (eq. 1) gives

.. math::

    \dot V = e_v^T \hat w - e_v^T D e_v + \tfrac12 e_p^T \dot K e_p
             + e_p^T K (\dot p_R - \tfrac{d}{dt} p_R).

The last term is absent from the paper's derivation, which takes the reference velocity as
the derivative of the reference pose; here the path reference (Sec. IV-C) outputs the
nominal path velocity while p_R is the closest path point to the robot, so when the user
holds the robot back p_R stalls while :math:`\dot p_R` stays at 0.5 m/s. It is reported as
``reference_term_J`` (it is dissipative, negative, in the runs measured so far).
The tank (eq. 5) stores :math:`\bar e_v^T \bar D \bar e_v` and pays for
:math:`\tfrac12 \bar e_p^T \dot{\bar K} \bar e_p`. Ports, with :math:`\hat w` rotated into
F_W by the base yaw: :math:`(\dot p_C - \dot p_R)^T \hat w` (the admittance's port) and
:math:`(\dot p_B - \dot p_R)^T \hat w`, :math:`\dot p_B` the logged base twist ``v_B``
rotated into F_W plus the yaw rate (the paper's port, valid under good tracking).

Integrals. The wrench the admittance uses is held over each 10 ms control step (w_hat is the
low-pass state, updated at 100 Hz, and is what the logs hold at the ticks), and so is the
reference velocity, so the port work of step k is exact from positions:
:math:`W_k = \hat w_k^T (p_{k+1} - p_k - \dot p_{R,k}\, dt)` for p = p_C or p_B. The
trapezoid rule on the sampled powers is reported alongside as a diagnostic.

Excess functional (the choice)
------------------------------
:math:`S(t) = \mathcal S(t) - \mathcal S(0) - \int_0^t (\dot p_C - \dot p_R)^T \hat w\, d\sigma`
with storage :math:`\mathcal S = V + e` when the run has a tank and :math:`\mathcal S = V`
without one (``tank_enabled`` of summary.json; the tank-off run still integrates e, but an
unbounded e is no storage). The issue's ``max_t S(t)`` measures from t = 0 only, and in a
run without a tank the damping's dissipation -∫ e_v^T D e_v (about 6.5 J in the first
second, when dp_C starts at rest and dp_R at 0.5 m/s) keeps S far below zero, so a later
stiffness injection hides under it. Passivity must hold from *every* initial time, so

.. math::

    \texttt{max\_storage\_excess\_J} = \max_{t_0 \le t} \big[S(t) - S(t_0)\big]

(the largest rise of S over any interval; :math:`t_0 = 0` is one of them, reported as
``max_storage_excess_from_start_J``). Also reported: ``injected_energy_J``, the sum of the
positive stiffness injections :math:`\tfrac12 \Delta c_k\, k_N |\bar e_p|^2`.

Integration error (how it is bounded)
-------------------------------------
Per step, exactly from the logs (each axis of eq. 1 is integrated exactly by the admittance
with held inputs, so the energy of the step splits exactly into port work, damping loss,
reference term and stiffness change; see :func:`passivity_ledger`):

- ``quadrature``: the tank integrates eq. 5 by the rectangle rule at the start of the step,
  :math:`dt\, \bar e_{v,k}^T \bar D \bar e_{v,k}`, against the exact damping loss of the
  step (tank runs only);
- ``timing``: the tank pays :math:`\tfrac12 \Delta c\, k_N |\bar e_{p,k}|^2` with the pose
  error of tick k while the admittance applies the new stiffness from tick k+1, i.e. with
  :math:`\bar e_{p,k+1}` (tank runs only);
- ``hold`` (a diagnostic, not part of E): the admittance holds p_R over the step and the
  reference jumps at the tick; the difference between the exact discrete reference term
  and the continuous one, :math:`\int e_p^T K (\dot p_R - \tfrac{d}{dt} p_R)`
  (trapezoid).

E(t) is the running sum of the absolute values of ``quadrature`` and ``timing``.

The verdict
-----------
The reference term is an energy flow the paper's derivation does not have (it would vanish
with :math:`\tfrac{d}{dt} p_R = \dot p_R` and a smooth reference): the path reference acts
as a second port. R(t) is its exact discrete supply, step by step: the held-reference
integral plus the jump of V when p_R and dp_R jump at a tick. The jumps matter where the
path's curvature is discontinuous: where an arc meets a line, dp_R loses the arc's yaw rate
and turns its linear part in one tick, and V jumps by about
:math:`\tfrac12 I_{zz} \Delta\omega^2` (0.26 J on the walking curve trial). R is reported
as ``reference_supply_J`` over the maximising interval; its continuous part
:math:`\int_0^t e_p^T K (\dot p_R - \tfrac{d}{dt} p_R)` (trapezoid) as
``reference_continuous_J``. Measured on
slope-tank-ideal (150 s): -35.5 J in total, strongly negative when the user holds the robot
back (p_R stalls ahead of p_C), positive parts 6 mJ, 4 mJ of it in the first second (the
robot starts at rest while dp_R is already 0.5 m/s and p_C runs ahead of p_R). ``passive``
is true when S never rises by more than the discretisation error plus the reference supply
over any interval,

.. math::

    \max_{t_0 \le t} \big[(S - E - R)(t) - (S - E - R)(t_0)\big] \le 10^{-9}\ J

(``excess_beyond_error_J``); ``integration_error_J`` is E over the maximising interval of S.
``passive_strict`` is the same test without the reference supply (the reference counted as
part of the system, not as a port): slope-tank-ideal fails it by 0.6 mJ (the start-up), and
on the walking robot, whose tracking couples into p_R, the reference supply reaches joules.
With a tank this checks that the tank's bookkeeping follows eq. 5 with the stiffness change
actually applied, that the yaw damping only dissipates and that the saturation only removes
energy (what is left of dS once the error terms are taken out); without a tank it exposes
every stiffness injection that the damping does not cover over the same interval. The same
test on the base port gives ``base_port_passive``, and ``tracking_term_abs_J`` =
:math:`\int |(p_C - p_B)^T K_P \hat w|` measures how far the run is from the tracking
assumption the paper uses to drop that term (``tracking_term_relative``: the same over
:math:`\int |(\dot p_C - \dot p_R)^T \hat w|`). The term is evaluated with the alignment
the command uses, :math:`(p_{C,k+1} - p_{B,k})^T K_P \hat w_k` (u_k is computed from the new
p_C and the measured p_B; the logged p_C - p_B of one tick is :math:`-\dot p_C dt` in
steady tracking, an artefact of the sampling).

Yaw stiffness and damping (angular variable admittance). When the log holds ``c_k_yaw``
and ``c_d_yaw`` (a run with a yaw policy, :mod:`guide_diagram.control.yaw_policies`), K and
D use :math:`c_{k,\psi} k_\psi` and :math:`c_{d,\psi} d_\psi`; the stiffness injection then
covers the yaw axis, :math:`\tfrac12 \Delta c_{k,\psi} k_\psi e_\psi^2`, and so does the
tank's payment (``tank_injection``); ``injected_energy_yaw_J`` and ``tank_paid_yaw_J``
report that part. Without them both factors are 1 (the paper's fixed yaw gains).

Measured results are in ``docs/design.md`` (Passivity).
"""

from __future__ import annotations

import numpy as np

from guide_diagram.control.admittance import AdmittanceParams
from guide_diagram.planar import pose_difference, rotate_planar

#: Keys log.npz must hold for the analysis.
REQUIRED_LOG_KEYS = (
    "t", "p_B", "p_R", "dp_R", "p_C", "dp_C", "v_B", "u", "w_hat", "c_k", "c_d", "tank",
    "storage",
)
#: Admittance parameters summary.json must hold.
REQUIRED_ADMITTANCE_KEYS = ("mass", "inertia_zz", "k_nominal", "k_yaw", "d_nominal", "d_yaw")
#: Float tolerance of the passivity test [J].
FLOAT_TOLERANCE_J = 1e-9


def interval_excess(S: np.ndarray) -> tuple[float, int, int]:
    """max over i0 <= i1 of S[i1] - S[i0] and its (i0, i1); 0 for a non-increasing S."""
    S = np.asarray(S, dtype=float)
    running_min = np.minimum.accumulate(S)
    rise = S - running_min
    i1 = int(np.argmax(rise))
    i0 = int(np.argmin(S[: i1 + 1]))
    return float(rise[i1]), i0, i1


def passivity_ledger(
    logs: dict[str, np.ndarray],
    admittance: dict,
    kp: np.ndarray,
    tank_enabled: bool,
) -> dict[str, np.ndarray]:
    """Per-sample and per-step energy terms of a run (see the module docstring).

    Per sample (N): ``V``, ``storage_total`` (V + e or V), ``P_C``, ``P_B`` (sampled port
    powers [W]), ``S``, ``S_B`` (excess functionals),
    ``E`` (running error bound). Per step (N-1): ``W_C``, ``W_B`` (port work), ``dissipation``
    (all axes) and ``dissipation_linear``, ``reference`` (discrete) and
    ``reference_continuous``, ``injection`` (applied stiffness change), ``tank_dissipation``,
    ``tank_injection``, ``tank_clip`` (saturation), ``quadrature``, ``timing``, ``hold``,
    ``P_track`` ((p_C,k+1 - p_B,k)^T K_P w_k [W], the alignment the command uses).
    """
    t = logs["t"]
    dt = np.diff(t)
    m, izz = float(admittance["mass"]), float(admittance["inertia_zz"])
    k_n, k_yaw = float(admittance["k_nominal"]), float(admittance["k_yaw"])
    d_n, d_yaw = float(admittance["d_nominal"]), float(admittance["d_yaw"])
    c_k, c_d = logs["c_k"].astype(float), logs["c_d"].astype(float)
    c_k_yaw = logs["c_k_yaw"].astype(float) if "c_k_yaw" in logs else np.ones_like(c_k)
    c_d_yaw = logs["c_d_yaw"].astype(float) if "c_d_yaw" in logs else np.ones_like(c_d)
    Md = np.array([m, m, izz])
    Kd = np.column_stack([c_k * k_n, c_k * k_n, c_k_yaw * k_yaw])
    Dd = np.column_stack([c_d * d_n, c_d * d_n, c_d_yaw * d_yaw])
    p_C, p_R, p_B = logs["p_C"], logs["p_R"], logs["p_B"]
    dp_C, dp_R = logs["dp_C"], logs["dp_R"]
    ep = pose_difference(p_C, p_R)
    ev = dp_C - dp_R
    V_axes = 0.5 * Md * ev**2 + 0.5 * Kd * ep**2
    V = V_axes.sum(axis=1)
    yaw = p_B[:, 2]
    w = rotate_planar(logs["w_hat"], yaw)
    dp_B = rotate_planar(logs["v_B"], yaw)
    P_C = np.sum(ev * w, axis=1)
    P_B = np.sum((dp_B - dp_R) * w, axis=1)

    # Step k -> k+1 with the inputs of tick k held (see the module docstring).
    wk, dpRk, Kk = w[:-1], dp_R[:-1], Kd[:-1]
    dC = pose_difference(p_C[1:], p_C[:-1])
    dB = pose_difference(p_B[1:], p_B[:-1])
    dR = pose_difference(p_R[1:], p_R[:-1])
    W_C_axes = wk * (dC - dpRk * dt[:, None])
    W_C = W_C_axes.sum(axis=1)
    W_B = np.sum(wk * (dB - dpRk * dt[:, None]), axis=1)
    # (p_C - p_B)^T K_P w with the alignment of the command: u_k uses the new p_C (tick k+1)
    # and the measured p_B of tick k (the logged p_C - p_B of one tick is -dp_C dt in steady
    # tracking, an artefact of the sampling).
    P_track = np.sum(pose_difference(p_C[1:], p_B[:-1]) * kp * wk, axis=1)
    z_end = dp_C[1:] - dpRk  # velocity error at the end of the step, held reference
    y_end = pose_difference(p_C[1:], p_R[:-1])  # pose error at the end of the step, held reference
    E_end = 0.5 * Md * z_end**2 + 0.5 * Kk * y_end**2
    # The reference acceleration the admittance held over the step (logged as ddp_R; older
    # logs: differences of dp_R, which are wrong by a jump/dt where dp_R jumps).
    a_R = logs["ddp_R"][:-1] if "ddp_R" in logs else (dp_R[1:] - dpRk) / dt[:, None]
    ref_int = Kk * dpRk * dt[:, None] * 0.5 * (ep[:-1] + y_end) + Md * a_R * (
        dC - dpRk * dt[:, None]
    )
    dissipation_axes = W_C_axes + ref_int - (E_end - V_axes[:-1])
    injection = 0.5 * np.sum((Kd[1:] - Kk) * ep[1:] ** 2, axis=1)
    ref_jump = np.sum(0.5 * Kk * (ep[1:] ** 2 - y_end**2) + 0.5 * Md * (ev[1:] ** 2
                                                                          - z_end**2), axis=1)
    reference = ref_int.sum(axis=1) + ref_jump
    reference_continuous = np.sum(
        Kk * 0.5 * (ep[:-1] + ep[1:]) * (dpRk * dt[:, None] - dR), axis=1
    )
    e = logs["tank"].astype(float)
    ev_lin, ep_lin = ev[:-1, :2], ep[:-1, :2]
    tank_dissipation = dt * np.sum(Dd[:-1, :2] * ev_lin**2, axis=1)
    tank_injection_yaw = 0.5 * np.diff(c_k_yaw) * k_yaw * ep[:-1, 2] ** 2
    tank_injection = 0.5 * np.diff(c_k) * k_n * np.sum(ep_lin**2, axis=1) + tank_injection_yaw
    injection_yaw = 0.5 * (Kd[1:, 2] - Kk[:, 2]) * ep[1:, 2] ** 2
    tank_clip = np.diff(e) - (tank_dissipation - tank_injection)
    dissipation_linear = dissipation_axes[:, :2].sum(axis=1)
    hold = np.abs(reference - reference_continuous)
    if tank_enabled:
        quadrature = np.abs(dissipation_linear - tank_dissipation)
        timing = np.abs(injection - tank_injection)
        storage_total = V + e
    else:
        quadrature = np.zeros_like(hold)
        timing = np.zeros_like(hold)
        storage_total = V.copy()
    cum = np.concatenate(([0.0], np.cumsum(W_C)))
    cum_B = np.concatenate(([0.0], np.cumsum(W_B)))
    S = storage_total - storage_total[0] - cum
    S_B = storage_total - storage_total[0] - cum_B
    E = np.concatenate(([0.0], np.cumsum(quadrature + timing)))
    R = np.concatenate(([0.0], np.cumsum(reference)))  # exact: jumps of p_R, dp_R included
    return {
        "R": R,
        "t": t, "V": V, "e": e, "storage_total": storage_total, "c_k": c_k,
        "c_k_yaw": c_k_yaw, "injection_yaw": injection_yaw,
        "tank_injection_yaw": tank_injection_yaw,
        "P_C": P_C, "P_B": P_B, "P_track": P_track, "S": S, "S_B": S_B, "E": E,
        "W_C": W_C, "W_B": W_B, "dissipation": dissipation_axes.sum(axis=1),
        "dissipation_linear": dissipation_linear, "reference": reference,
        "reference_continuous": reference_continuous, "injection": injection,
        "tank_dissipation": tank_dissipation, "tank_injection": tank_injection,
        "tank_clip": tank_clip, "quadrature": quadrature, "timing": timing, "hold": hold,
        "velocity_error_B": logs["v_B"] - logs["u"],
        "pose_offset_CB": pose_difference(p_C, p_B),
    }


def _trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _excess_report(S: np.ndarray, E: np.ndarray, R: np.ndarray, t: np.ndarray,
                   R_continuous: np.ndarray | None = None) -> dict:
    excess, i0, i1 = interval_excess(S)
    beyond, _, _ = interval_excess(S - E - R)
    strict, _, _ = interval_excess(S - E)
    return {
        "max_storage_excess_J": excess,
        "max_storage_excess_from_start_J": float(np.max(S)),
        "excess_interval_s": [float(t[i0]), float(t[i1])],
        "integration_error_J": float(E[i1] - E[i0]),
        "reference_supply_J": float(R[i1] - R[i0]),
        **({} if R_continuous is None else
           {"reference_continuous_J": float(R_continuous[i1] - R_continuous[i0])}),
        "excess_beyond_error_J": beyond,
        "passive": bool(beyond <= FLOAT_TOLERANCE_J),
        "excess_beyond_error_strict_J": strict,
        "passive_strict": bool(strict <= FLOAT_TOLERANCE_J),
    }


def analyze_logs(logs: dict[str, np.ndarray], summary: dict) -> tuple[dict, dict]:
    """(passivity.json content, ledger arrays) for a run's logs and summary."""
    adm = summary["admittance"]
    kp = np.asarray(adm.get("kp", AdmittanceParams().kp), dtype=float)
    tank_enabled = summary.get("tank_enabled")
    source = "summary.json"
    if tank_enabled is None:
        tank_enabled, source = True, "assumed (summary.json has no tank_enabled)"
    tank_enabled = bool(tank_enabled)
    L = passivity_ledger(logs, adm, kp, tank_enabled)
    t = L["t"]
    R = L["R"]
    R_cont = np.concatenate(([0.0], np.cumsum(L["reference_continuous"])))
    main = _excess_report(L["S"], L["E"], R, t, R_cont)
    base = _excess_report(L["S_B"], L["E"], R, t)
    k_inj = int(np.argmax(L["injection"]))
    port_abs = _trapezoid(np.abs(L["P_C"]), t)
    track_abs = float(np.sum(np.abs(L["P_track"]) * np.diff(t)))
    result = {
        "scenario": summary.get("scenario"),
        "tank_enabled": tank_enabled,
        "tank_enabled_source": source,
        "storage_function": "V + e (eq. 7 + tank eq. 5)" if tank_enabled else "V (eq. 7)",
        "excess_definition": (
            "S(t) = storage(t) - storage(0) - int_0^t (dp_C - dp_R)^T w_hat; "
            "max_storage_excess_J = max over t0 <= t of S(t) - S(t0) (passivity from any "
            "start); max_storage_excess_from_start_J = max_t S(t)"
        ),
        "error_bound": (
            "E = running sum of |tank rectangle rule - exact step dissipation| (tank runs), "
            "|stiffness paid at tick k - applied at tick k+1| (tank runs) and |held-reference "
            "term - continuous reference term|"
        ),
        "passive_rule": (
            "passive iff over every interval S rises by at most E plus the continuous "
            "reference supply R = int e_p^T K (dp_R - d/dt p_R) (the path reference's port); "
            "passive_strict: at most E"
        ),
        **main,
        "integration_error_total_J": float(L["E"][-1]),
        "quadrature_error_J": float(L["quadrature"].sum()),
        "timing_error_J": float(L["timing"].sum()),
        "hold_error_J": float(L["hold"].sum()),
        "storage_initial_J": float(L["storage_total"][0]),
        "storage_final_J": float(L["storage_total"][-1]),
        "V_max_J": float(L["V"].max()),
        "storage_log_mismatch_J": float(np.max(np.abs(L["V"] - logs["storage"]))),
        "port_energy_J": float(L["W_C"].sum()),
        "port_energy_trapezoid_J": _trapezoid(L["P_C"], t),
        "port_energy_abs_J": port_abs,
        "dissipation_J": float(L["dissipation"].sum()),
        "dissipation_linear_J": float(L["dissipation_linear"].sum()),
        "tank_dissipation_J": float(L["tank_dissipation"].sum()),
        "tank_paid_J": float(L["tank_injection"].sum()),
        "tank_clipped_J": float(L["tank_clip"].sum()),
        "tank_min_J": float(L["e"].min()),
        "tank_max_J": float(L["e"].max()),
        "injected_energy_J": float(np.clip(L["injection"], 0.0, None).sum()),
        "released_energy_J": float(-np.clip(L["injection"], None, 0.0).sum()),
        "injected_energy_yaw_J": float(np.clip(L["injection_yaw"], 0.0, None).sum()),
        "tank_paid_yaw_J": float(L["tank_injection_yaw"].sum()),
        "c_k_yaw_range": [float(L["c_k_yaw"].min()), float(L["c_k_yaw"].max())],
        "largest_injection_J": float(L["injection"][k_inj]),
        "largest_injection_t_s": float(t[k_inj + 1]),
        "reference_term_J": float(L["reference"].sum()),
        "reference_term_continuous_J": float(L["reference_continuous"].sum()),
        "reference_term_positive_J": float(np.clip(L["reference_continuous"], 0, None).sum()),
        "base_port_energy_J": float(L["W_B"].sum()),
        "base_port_energy_trapezoid_J": _trapezoid(L["P_B"], t),
        **{f"base_port_{k}": v for k, v in base.items()},
        "port_difference_J": float(np.sum(L["W_B"] - L["W_C"])),
        "tracking_term_J": float(np.sum(L["P_track"] * np.diff(t))),
        "tracking_term_abs_J": track_abs,
        "tracking_term_relative": track_abs / port_abs if port_abs > 0 else None,
        "pose_offset_CB_max_m": float(np.max(np.linalg.norm(L["pose_offset_CB"][:, :2],
                                                            axis=1))),
        "velocity_tracking_error_rms": float(np.sqrt(np.mean(np.sum(
            L["velocity_error_B"][:, :2] ** 2, axis=1)))),
        "kp": kp.tolist(),
        "duration_s": float(t[-1] - t[0]),
        "samples": int(t.size),
    }
    return result, L
