"""Matplotlib figures of runs. Core modules never import this one."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lubdem.io import read_frame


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
