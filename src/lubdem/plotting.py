"""Matplotlib figures of runs. Core modules never import this one."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lubdem.io import read_frame, read_walls


def snapshot(run_h5: str | Path, out_png: str | Path, frame: int = -1) -> Path:
    """Particles of one frame coloured by speed [m/s]: x-z side view in 3D, x-y in 2D."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    t, f = read_frame(run_h5, frame)
    x, r = f["position"], f["radius"]
    speed = np.linalg.norm(f["velocity"], axis=1)
    vert = x.shape[1] - 1
    order = np.argsort(x[:, 1]) if x.shape[1] == 3 else np.arange(len(r))  # far grains first
    fig, ax = plt.subplots(figsize=(5, 5), dpi=120)
    _draw_walls(ax, read_walls(run_h5), t, x, r, vert)
    circles = PatchCollection([Circle((x[i, 0], x[i, vert]), r[i]) for i in order],
                              cmap="viridis", edgecolor="k", linewidth=0.2)
    circles.set_array(speed[order])
    ax.add_collection(circles)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel(("y" if vert == 1 else "z") + " [m]")
    ax.set_title(f"t = {t:.3f} s, {len(r)} grains")
    fig.colorbar(circles, ax=ax, label="speed [m/s]", shrink=0.8)
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
    return Path(out_png)


def _draw_walls(ax, arrays: dict, t: float, x: np.ndarray, r: np.ndarray, vert: int) -> None:
    """The walls at time t, projected on the snapshot's plane: translucent grey faces (3D)
    or lines (2D, where each wall is a strip across z)."""
    from matplotlib.collections import PolyCollection

    from lubdem.walls import Walls
    from lubdem.walls.tessellate import triangles, view_box

    if not arrays:
        return
    walls = Walls.from_arrays(arrays)
    dim = x.shape[1]
    points, tris, _ = triangles(walls.at(t), walls.body, *view_box(x, r), dim)
    flat = points[:, [0, vert]][tris]
    ax.add_collection(PolyCollection(flat, facecolors=(0.5, 0.5, 0.5, 0.12),
                                     edgecolors=(0.3, 0.3, 0.3, 0.6 if dim == 2 else 0.0),
                                     linewidths=1.0))


#: Line styles of the contact models in restitution plots.
MODEL_STYLE = {"lubrication_paper": ("tab:blue", "o"), "lubrication_rough": ("tab:red", "s"),
               "lubrication_rough_exact": ("tab:green", "D"),
               "lubrication_paper_exact": ("tab:purple", "v"), "kelvin_voigt": ("tab:gray", "^")}


def drop_test_rows(table: dict[str, list]) -> list[dict]:
    """Finished drop-test points of a sweep table (``sweep.read_results``) as row dicts, each
    with ``e``: the restitution from rebound heights (Eq. 22), or from velocities where there
    is no gravity to define heights, and ``model``: its ``analysis.restitution.model_label``."""
    from lubdem.analysis.restitution import model_label

    names = list(table)
    rows = [dict(zip(names, vals)) for vals in zip(*table.values())]
    rows = [r for r in rows if r.get("status") == "ok" and r.get("scenario") == "drop_test"
            and isinstance(r.get("impact_velocity"), float) and r["impact_velocity"] > 0]
    for r in rows:
        e_h = r.get("restitution_height")
        r["e"] = e_h if isinstance(e_h, (int, float)) else r["restitution_velocity"]
        r["model"] = model_label(r["contact_model"], r.get("film_resistance") or None)
    return rows


def restitution_figures(table: dict[str, list], out_dir: str | Path) -> list[Path]:
    """The paper's Figs. 4 and 5 from a drop-test sweep: restitution (Eq. 22, from rebound
    heights) against impact speed, one panel per contact model and one line per viscosity;
    and against the Stokes number (Eq. 23, log axis) with each model's closed form, the
    Legendre et al. (2006) correlation and the experiments' critical St of about 10."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lubdem.analysis import restitution as theory

    rows = drop_test_rows(table)
    if not rows:
        raise ValueError("no finished drop-test points in this table")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    models = [m for m in MODEL_STYLE if any(r["model"] == m for r in rows)]
    models += sorted({r["model"] for r in rows} - set(models))
    mus = sorted({r["viscosity"] for r in rows})
    cmap = plt.get_cmap("viridis", max(len(mus), 2))

    fig, axes = plt.subplots(1, len(models), figsize=(4.2 * len(models), 3.8), dpi=120,
                             sharey=True, squeeze=False)
    for ax, model in zip(axes[0], models):
        for k, mu in enumerate(mus):
            pts = sorted((r["impact_velocity"], r["e"]) for r in rows
                         if r["model"] == model and r["viscosity"] == mu)
            if pts:
                v, e = zip(*pts)
                ax.plot(v, e, "o-", ms=3.5, color=cmap(k), label=f"{mu * 1e3:g} cP")
        ax.set_xscale("log")
        ax.set_title(model)
        ax.set_xlabel("impact speed at the shell edge [m/s]")
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("restitution e = sqrt(h2/h1) [-]")
    axes[0][0].legend(fontsize=7, title="viscosity", title_fontsize=7)
    fig.tight_layout()
    speed_png = out / "restitution_vs_speed.png"
    fig.savefig(speed_png)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    st_all = np.array([r["stokes_number"] for r in rows])
    grid = np.geomspace(max(st_all.min(), 1e-2) * 0.8, st_all.max() * 1.25, 400)
    for model in models:
        color, marker = MODEL_STYLE.get(model, ("k", "x"))
        mine = [r for r in rows if r["model"] == model]
        st = np.array([r["stokes_number"] for r in mine])
        e = np.array([r["e"] for r in mine])
        ax.plot(st, e, marker, ls="none", ms=4, color=color, alpha=0.8, label=model)
        e_d, width = mine[0]["dry_restitution"], mine[0]["film_log_width"]
        if width:  # (None: a wet solid model, no closed form)
            ax.plot(grid, theory.closed_form_restitution(grid, e_d, width), "-", color=color,
                    lw=1, label=f"closed form, St_c = {theory.critical_stokes(e_d, width):.1f}")
    r0 = rows[0]
    legendre_ratio = r0["stokes_number_legendre"] / r0["stokes_number"]
    e_dry = max(r["dry_restitution"] for r in rows)
    ax.plot(grid, theory.legendre_restitution(grid * legendre_ratio, e_dry), "k--", lw=1,
            label="Legendre et al. 2006")
    ax.axvline(theory.EXPERIMENT_CRITICAL_STOKES, color="k", ls=":", lw=1,
               label="experiments' St_c ~ 10")
    ax.set_xscale("log")
    ax.set_ylim(-0.03, 1.05)
    ax.set_xlabel("Stokes number St = m v / (6 pi mu r^2) [-]")
    ax.set_ylabel("restitution e = sqrt(h2/h1) [-]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    stokes_png = out / "restitution_vs_stokes.png"
    fig.savefig(stokes_png)
    plt.close(fig)
    return [speed_png, stokes_png]


def pfc2d_figure(rows: list[dict], out_png: str | Path, target: float = 4.0,
                 band: float = 1.25) -> Path:
    """St_c of ``lubrication_pfc2d`` against Lambda (``lubdem.reproduce.pfc2d`` rows): one
    panel per shell ratio, a line per film option and guard, a marker per viscosity; the
    paper's St_c = ``target`` with the band target / band .. target * band shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lubdem.reproduce.pfc2d import measured

    shells = sorted({r["shell_ratio"] for r in rows}, reverse=True)
    fig, axes = plt.subplots(1, len(shells), figsize=(5.2 * len(shells), 4.2), dpi=120,
                             squeeze=False, sharey=True)
    styles = {("both", False): "C0", ("both", True): "C1", ("approach", False): "C2",
              ("approach", True): "C3"}
    markers = dict(zip(sorted({r["viscosity"] for r in rows}), "os^vD"))
    for ax, shell in zip(axes[0], shells):
        ax.axhspan(target / band, target * band, color="0.9")
        ax.axhline(target, color="k", ls=":", lw=1, label=f"paper, St_c ~ {target:g}")
        for (film, guard), color in styles.items():
            mine = sorted((r for r in rows if r["shell_ratio"] == shell and r["film"] == film
                           and r["guard"] == guard and measured(r["critical_stokes"])),
                          key=lambda r: r["lambda"])
            if not mine:
                continue
            ax.plot([r["lambda"] for r in mine], [r["critical_stokes"] for r in mine], "-",
                    color=color, lw=0.8, alpha=0.6,
                    label=f"film on {film}, guard {'on' if guard else 'off'}")
            for r in mine:
                ax.plot(r["lambda"], r["critical_stokes"], markers[r["viscosity"]], ms=4,
                        color=color, mfc="none")
        for mu, m in markers.items():
            ax.plot([], [], m, color="k", mfc="none", ms=4, label=f"{mu * 1e3:g} cP")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("Lambda = (c/m) dt / h_0 [-]")
        ax.set_title(f"shell s = {shell:g} r")
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("critical Stokes number St_c [-]")
    axes[0][-1].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)
    return Path(out_png)
