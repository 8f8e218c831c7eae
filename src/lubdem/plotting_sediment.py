"""Figures of the sediment-transport study (the paper's Figs. 7-17): snapshots, kinetic-energy
curves, the lubrication / Kelvin-Voigt percentages, clump statistics, the energy budget and
an animation. Inputs are run directories (run.h5) and ``analysis.sediment`` tables."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lubdem.io import frame_count, read_fluid_frame, read_frame, read_series

MODEL_COLORS = {"kelvin_voigt": "tab:gray", "lubrication": "tab:red"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_frame(ax, run_h5: Path, k: int, *, speed_max: float | None = None,
               arrows: bool = True):
    """Grains of frame k coloured by speed, black arrows for grain velocities and blue arrows
    for the fluid's cell velocities (2D runs; 3D runs show the x-y projection). Returns the
    grain collection (for a colour bar) and the frame's time."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    t, f = read_frame(run_h5, k)
    x, r, v = f["position"], f["radius"], f["velocity"]
    speed = np.linalg.norm(v, axis=1)
    circles = PatchCollection([Circle((x[i, 0], x[i, 1]), r[i]) for i in range(len(r))],
                              cmap="viridis", edgecolor="k", linewidth=0.1)
    circles.set_array(speed)
    circles.set_clim(0.0, speed_max if speed_max else max(float(speed.max(initial=0)), 1e-9))
    ax.add_collection(circles)
    if arrows:
        try:
            _, cells, grid = read_fluid_frame(run_h5, k)
        except (KeyError, IndexError):
            cells = None
        if cells is not None:
            lo, hi, shape = grid["lo"], grid["hi"], grid["shape"]
            u = cells["velocity"]
            if u.ndim == 4:  # 3D: average across z
                u = u.mean(axis=2)
            xc = [lo[a] + (np.arange(shape[a]) + 0.5) * (hi[a] - lo[a]) / shape[a]
                  for a in range(2)]
            gx, gy = np.meshgrid(xc[0], xc[1], indexing="ij")
            cell = (hi[0] - lo[0]) / shape[0]
            umax = max(float(np.linalg.norm(u, axis=-1).max(initial=0.0)), 1e-12)
            ax.quiver(gx, gy, u[..., 0], u[..., 1], color="tab:blue", angles="xy",
                      scale_units="xy", scale=umax / cell, width=0.0015, alpha=0.7)
        if len(r):
            vmax = max(float(speed.max()), 1e-12)
            ax.quiver(x[:, 0], x[:, 1], v[:, 0], v[:, 1], color="k", angles="xy",
                      scale_units="xy", scale=vmax / (4.0 * r.max()), width=0.0012)
    ax.set_aspect("equal")
    return circles, t


def snapshot_pair(runs: dict[str, Path], out_png: Path, frame: int = -1,
                  title: str = "") -> Path:
    """Snapshots of the same case and instant under each contact model, one row per model
    (the paper's Figs. 7-13: grains coloured by speed, grain and fluid velocity arrows)."""
    plt = _plt()
    speed_max = 0.0
    for run in runs.values():
        _, f = read_frame(run / "run.h5", frame)
        speed_max = max(speed_max, float(np.linalg.norm(f["velocity"], axis=1).max(initial=0)))
    fig, axes = plt.subplots(len(runs), 1, figsize=(10, 2.3 * len(runs) + 0.6), dpi=110,
                             squeeze=False)
    for ax, (model, run) in zip(axes[:, 0], runs.items()):
        circles, t = draw_frame(ax, run / "run.h5", frame, speed_max=speed_max)
        cfg_lo, cfg_hi = _channel_extent(run / "run.h5")
        ax.set_xlim(cfg_lo[0], cfg_hi[0])
        ax.set_ylim(cfg_lo[1], cfg_hi[1])
        ax.set_title(f"{model}, t = {t:.2f} s", fontsize=9)
        ax.set_ylabel("y [m]")
        fig.colorbar(circles, ax=ax, label="grain speed [m/s]", shrink=0.9, pad=0.01)
    axes[-1, 0].set_xlabel("x [m] (flow from left to right; arrows: blue the fluid, the "
                           "fastest one cell long; black the grains, the fastest 2 d long)")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
    return out_png


def _channel_extent(run_h5: Path):
    import h5py

    with h5py.File(run_h5, "r") as f:
        return f["fluid"].attrs["lo"], f["fluid"].attrs["hi"]


def ke_curves(groups: dict[str, dict[str, list[Path]]], out_png: Path) -> Path:
    """Cumulative system-averaged kinetic energy (top) and kinetic energy per particle
    (bottom) against time, one column per group (e.g. grain count), Kelvin-Voigt and
    lubrication; the first seed bold, the others faint (the paper's Figs. 14-16).
    groups: label -> model -> run directories (one per seed)."""
    plt = _plt()
    fig, axes = plt.subplots(2, len(groups), figsize=(4.2 * len(groups), 6.0), dpi=110,
                             squeeze=False, sharex=True)
    for col, (label, models) in enumerate(groups.items()):
        for model, runs in models.items():
            for k, run in enumerate(runs):
                s = read_series(run / "run.h5")
                style = dict(color=MODEL_COLORS.get(model, "k"), lw=1.6 if k == 0 else 0.7,
                             alpha=1.0 if k == 0 else 0.45, label=model if k == 0 else None)
                axes[0, col].plot(s["time"], s["cumulative_ke"] * 1e9, **style)
                axes[1, col].plot(s["time"], s["ke_per_particle"] * 1e9, **style)
        axes[0, col].set_title(label, fontsize=9)
        axes[1, col].set_xlabel("time [s]")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("cumulative KE / N0 [nJ s]")
    axes[1, 0].set_ylabel("KE / N0 [nJ]")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
    return out_png


def percent_figure(case_rows: list[dict], out_png: Path) -> Path:
    """The paper's Fig. 17 over the whole matrix: lubrication's cumulative kinetic energy as
    a percentage of Kelvin-Voigt's, per case, mean over seeds with the min-max range, and
    the paper's 75-85 % band."""
    plt = _plt()
    mus = sorted({c["viscosity"] for c in case_rows})
    fig, axes = plt.subplots(1, len(mus), figsize=(4.0 * len(mus), 3.6), dpi=110,
                             sharey=True, squeeze=False)
    inflows = sorted({c["inflow_velocity"] for c in case_rows})
    width = 0.8 / max(len(inflows), 1)
    for ax, mu in zip(axes[0], mus):
        mine = [c for c in case_rows if c["viscosity"] == mu]
        counts = sorted({c["count"] for c in mine})
        for j, u in enumerate(inflows):
            for i, n in enumerate(counts):
                c = next((c for c in mine if c["count"] == n and c["inflow_velocity"] == u),
                         None)
                if c is None:
                    continue
                s = c["ke_percent"]
                xpos = i + (j - (len(inflows) - 1) / 2) * width
                ax.bar(xpos, s["mean"], width * 0.9, color=f"C{j}",
                       label=f"inflow {u:g} m/s" if i == 0 else None)
                ax.errorbar(xpos, s["mean"], yerr=[[s["mean"] - s["min"]],
                                                   [s["max"] - s["mean"]]],
                            color="k", capsize=3, lw=1)
        ax.axhspan(75, 85, color="tab:green", alpha=0.15, label="paper: 15-25 % less")
        ax.axhline(100, color="k", lw=0.8)
        ax.set_xticks(range(len(counts)), [str(n) for n in counts])
        ax.set_xlabel("grains N0")
        ax.set_title(f"mu = {mu:g} Pa s", fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    axes[0, 0].set_ylabel("cumulative KE, lubrication / KV [%]")
    axes[0, 0].set_ylim(60, 115)
    axes[0, 0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
    return out_png


def studies_figure(rows: list[dict], out_png: Path, band: tuple[float, float]) -> Path:
    """The sediment studies: per study, grain count and case, the lubricated run's
    cumulative kinetic energy as a percentage of Kelvin-Voigt's over the whole run (left) and
    after the grains have settled (right), mean over seeds with the 95 % confidence interval,
    and the paper's band."""
    plt = _plt()
    labels = [f"{r['name']}, N = {r['count']}, {r['case']}" for r in rows]
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 1.2 + 0.28 * len(rows)), dpi=110,
                             sharey=True)
    studies = sorted({r["name"] for r in rows})
    for ax, key, title in ((axes[0], "ke_percent", "whole run"),
                           (axes[1], "ke_percent_after_settling", "after settling")):
        for i, r in enumerate(rows):
            s = r[key]
            err = [[s["mean"] - s["ci95_low"]], [s["ci95_high"] - s["mean"]]]
            ax.errorbar(s["mean"], i, xerr=None if math.isnan(s["ci95_low"]) else err,
                        fmt="o", color=f"C{studies.index(r['name'])}", capsize=3, ms=4)
        ax.axvspan(*band, color="tab:green", alpha=0.15, label="paper: 15-25 % less")
        ax.axvline(100, color="k", lw=0.8)
        ax.set_xlabel(f"cumulative KE, film / Kelvin-Voigt [%], {title}")
        ax.grid(alpha=0.3, axis="x")
    axes[0].set_yticks(range(len(rows)), labels, fontsize=7)
    axes[0].invert_yaxis()
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
    return out_png


def clump_figure(case_rows: list[dict], runs: dict[str, Path], out_png: Path,
                 label: str = "") -> Path:
    """Left: time integral of the number of suspended clumps per case for both models
    (means over seeds). Right: size histogram of suspended clumps over time in one case
    (``runs``: model -> run directory), stacked by size."""
    plt = _plt()
    from lubdem.analysis.clumps import SIZE_BINS

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 3.8), dpi=110,
                                  gridspec_kw={"width_ratios": [1.3, 1]})
    names = [f"{c['count']}/{c['viscosity']:g}/{c['inflow_velocity']:g}" for c in case_rows]
    xs = np.arange(len(case_rows))
    ax.bar(xs - 0.2, [c["clump_time_kv"] for c in case_rows], 0.4, color=MODEL_COLORS[
        "kelvin_voigt"], label="kelvin_voigt")
    ax.bar(xs + 0.2, [c["clump_time_lub"] for c in case_rows], 0.4, color=MODEL_COLORS[
        "lubrication"], label="lubrication")
    ax.set_xticks(xs, names, rotation=70, fontsize=6)
    ax.set_xlabel("case: grains / viscosity [Pa s] / inflow [m/s]")
    ax.set_ylabel("suspended clumps x time [s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    for k, (model, run) in enumerate(runs.items()):
        s = read_series(run / "run.h5")
        stack = [s[f"suspended_size_{b}"] for b in SIZE_BINS]
        if k == 0:
            ax2.stackplot(s["time"], *stack, labels=[f"size {b.replace('_', '-')}"
                                                     for b in SIZE_BINS], alpha=0.8)
            ax2.set_title(f"{label}\nsuspended clumps by size: {model} filled, "
                          "the other model as a line", fontsize=8)
        else:
            ax2.plot(s["time"], np.sum(stack, axis=0), "k-", lw=1.2, label=f"{model}: all")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("suspended clumps")
    ax2.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
    return out_png


def budget_figure(run: Path, out_png: Path, title: str = "") -> Path:
    """The energy budget of one run over time: each term (physics.md sec. 8) from the start,
    and the residual against the sum of the absolute terms."""
    plt = _plt()
    from lubdem.analysis.energy import BUDGET_TERMS, energy_budget

    s = read_series(run / "run.h5")
    start = {k: v[0] for k, v in s.items()}
    rows = [energy_budget(start, {k: v[i] for k, v in s.items()}, s["outlet_energy"][i])
            for i in range(len(s["time"]))]
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 6), dpi=110, sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    for term in BUDGET_TERMS:
        vals = np.array([r[term] for r in rows]) * 1e6
        if np.any(vals != 0):
            ax.plot(s["time"], vals, label=term.replace("_", " "))
    ax.set_ylabel("change or work since t = 0 [uJ]")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=9)
    ax2.plot(s["time"], [100 * r["relative_residual"] for r in rows], "k-")
    ax2.axhline(1, color="r", ls=":")
    ax2.axhline(-1, color="r", ls=":")
    ax2.set_ylabel("residual [% of |terms|]")
    ax2.set_xlabel("time [s]")
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
    return out_png


def animation(run: Path, out_gif: Path, fps: int = 10) -> Path:
    """GIF of a run's frames (grains coloured by speed with velocity arrows)."""
    plt = _plt()
    from matplotlib.animation import FuncAnimation, PillowWriter

    h5 = run / "run.h5"
    n = frame_count(h5)
    lo, hi = _channel_extent(h5)
    fig, ax = plt.subplots(figsize=(9, 2.4), dpi=90)

    def show(k):
        ax.clear()
        _, t = draw_frame(ax, h5, k, speed_max=0.3)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_title(f"t = {t:.2f} s", fontsize=9)
        return []

    anim = FuncAnimation(fig, show, frames=n, blit=False)
    anim.save(out_gif, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out_gif
