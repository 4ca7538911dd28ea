"""Figures of a run: the paper's Fig. 3 (stopping test), Fig. 4 (slope and tank), a top view."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path as FilePath
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from guide_diagram.evaluation.metrics import along_path_velocity  # noqa: E402

if TYPE_CHECKING:
    from guide_diagram.evaluation.metrics import RunDescription


def plot_stop_force(logs: dict[str, np.ndarray], t_force: float, out: FilePath) -> None:
    """Fig. 3: force estimate along x_B, position and velocity along x_R, dashed line at t_force."""
    t = logs["t"]
    yaw0 = logs["p_R"][0, 2]
    heading = np.array([np.cos(yaw0), np.sin(yaw0)])
    position = (logs["p_B"][:, :2] - logs["p_B"][0, :2]) @ heading
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    axes[0].plot(t, logs["w_hat"][:, 0], label=r"$\hat w_x$ (estimate)")
    axes[0].plot(t, logs["w_true"][:, 0], "--", color="gray", label=r"$w_x$ (applied)")
    axes[0].set_ylabel("force along $x_B$ [N]")
    axes[0].legend(loc="lower left")
    axes[1].plot(t, position)
    axes[1].set_ylabel("position along $x_R$ [m]")
    axes[2].plot(t, along_path_velocity(logs))
    axes[2].set_ylabel("velocity along $x_R$ [m/s]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.axvline(t_force, color="k", linestyle="--", linewidth=1)
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def plot_slope_tank(logs: dict[str, np.ndarray], out: FilePath) -> None:
    """Fig. 4: slope (estimate and truth), c_k, c_d and the tank energy."""
    t = logs["t"]
    fig, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    axes[0].plot(t, logs["phi_hat"], label=r"$\hat\phi$")
    axes[0].plot(t, logs["phi_true"], "--", color="gray", label=r"$\phi$ (truth)")
    axes[0].set_ylabel(r"$\phi$ [rad]")
    axes[0].legend(loc="best")
    axes[1].plot(t, logs["c_k"])
    axes[1].set_ylabel("$c_k$")
    axes[2].plot(t, logs["c_d"])
    axes[2].set_ylabel("$c_d$")
    axes[3].plot(t, logs["tank"])
    axes[3].set_ylabel("tank energy [J]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def plot_walk(logs: dict[str, np.ndarray], out: FilePath) -> None:
    """A walk: top view of the base and its forward, lateral and yaw speeds."""
    t = logs["t"]
    fig, axes = plt.subplots(2, 1, figsize=(7, 7))
    axes[0].plot(logs["p_B"][:, 0], logs["p_B"][:, 1])
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    for i, label in enumerate(("$v_x$ [m/s]", "$v_y$ [m/s]", r"$\omega_z$ [rad/s]")):
        axes[1].plot(t, logs["v_B"][:, i], label=label)
        axes[1].plot(t, logs["u"][:, i], "--", color="gray", linewidth=0.8)
    axes[1].set_xlabel("time [s]")
    axes[1].legend(loc="best")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def plot_top_view(built: RunDescription, logs: dict[str, np.ndarray], out: FilePath) -> None:
    """Path, reference p_R, compliant pose p_C and base p_B seen from above."""
    path = built.path
    s = np.linspace(0.0, path.length, max(200, int(path.length * 20)))
    xy = np.array([path.pose_at(si)[:2] for si in s])
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot(xy[:, 0], xy[:, 1], color="lightgray", linewidth=6, label="path")
    ax.plot(logs["p_R"][:, 0], logs["p_R"][:, 1], label="$p_R$")
    ax.plot(logs["p_C"][:, 0], logs["p_C"][:, 1], "--", label="$p_C$")
    ax.plot(logs["p_B"][:, 0], logs["p_B"][:, 1], ":", label="$p_B$")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def _save_directly(path: FilePath, draw: Callable[[FilePath], None]) -> None:
    draw(path)


def plot_run(
    built: RunDescription,
    logs: dict[str, np.ndarray],
    out_dir: FilePath,
    writer: Callable[[FilePath, Callable[[FilePath], None]], None] = _save_directly,
) -> list[FilePath]:
    """Every figure that applies to the run; returns the files written.

    ``writer(path, draw)`` saves one figure (``draw(target)`` writes the PNG); the runner
    passes one that writes under a temporary name and renames.
    """
    figures: dict[str, Callable[[FilePath], None]] = {
        "top_view.png": lambda f: plot_top_view(built, logs, f),
        "slope_tank.png": lambda f: plot_slope_tank(logs, f),
    }
    if built.scenario.scripted_wrench:
        t_force = min(e.start for e in built.scenario.scripted_wrench)
        figures["stop_force.png"] = lambda f: plot_stop_force(logs, t_force, f)
    written = []
    for name, draw in figures.items():
        writer(out_dir / name, draw)
        written.append(out_dir / name)
    return written
