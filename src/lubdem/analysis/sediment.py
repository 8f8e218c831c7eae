"""The sediment matrix's comparison (physics.md sec. 8, the paper's Fig. 17): for each case
(grain count, viscosity, inflow) and initial state (seed), the lubrication run against the
Kelvin-Voigt run, then the spread over seeds.

Input: a sweep table (``sweep.read_results``) with the axes ``case`` (``KV_CASE`` and
``LUB_CASE``), ``scenario.count``, ``fluid.viscosity``, ``scenario.inflow_velocity`` and
``run.seed``, and the sediment scenario's summary columns.
"""

from __future__ import annotations

import math

import numpy as np

KV_CASE = "kelvin_voigt"
LUB_CASE = "lubrication"
#: Sweep columns that name a case; with ``run.seed`` they name an initial state.
CASE_KEYS = ("scenario.count", "fluid.viscosity", "scenario.inflow_velocity")
SEED_KEY = "run.seed"


def table_rows(table: dict[str, list]) -> list[dict]:
    """Finished sediment points as row dicts."""
    names = list(table)
    rows = [dict(zip(names, vals)) for vals in zip(*table.values())]
    return [r for r in rows if r.get("status") == "ok"
            and r.get("scenario") == "sediment_transport"]


def paired_runs(rows: list[dict], reference: str = KV_CASE, keys=CASE_KEYS):
    """(key, reference run, case, that case's run) for every initial state (``keys`` and the
    seed) that has the reference and another case, in key order."""
    by_key: dict[tuple, dict[str, dict]] = {}
    for r in rows:
        by_key.setdefault(tuple(r[k] for k in (*keys, SEED_KEY)), {})[r["case"]] = r
    for key, runs in sorted(by_key.items()):
        if reference in runs:
            for case, run in runs.items():
                if case != reference:
                    yield key, runs[reference], case, run


def pairs(rows: list[dict]) -> list[dict]:
    """One entry per (case, seed) that has both models: the case keys, the seed, and the
    ratios lubrication / Kelvin-Voigt in percent of the cumulative kinetic energy
    (``ke_percent``) and of the suspended-clump time (time integral of the count of
    suspended clumps; ``clump_time_lub``, ``clump_time_kv`` [s])."""
    out = []
    for key, kv, case, lub in paired_runs(rows):
        if case != LUB_CASE:
            continue
        out.append({
            **dict(zip((*CASE_KEYS, SEED_KEY), key)),
            "ke_percent": 100.0 * lub["cumulative_ke"] / kv["cumulative_ke"],
            "cumulative_ke_lub": lub["cumulative_ke"], "cumulative_ke_kv": kv["cumulative_ke"],
            "clump_time_lub": lub["suspended_clump_time"],
            "clump_time_kv": kv["suspended_clump_time"],
            "peak_clumps_lub": lub["peak_suspended_clumps"],
            "peak_clumps_kv": kv["peak_suspended_clumps"],
            "outlet_lub": lub["grains_outlet"], "outlet_kv": kv["grains_outlet"],
            "budget_residual": max(abs(lub["budget_relative_residual"]),
                                   abs(kv["budget_relative_residual"])),
            "run_dir_lub": lub["run_dir"], "run_dir_kv": kv["run_dir"],
        })
    return out


def spread(values) -> dict[str, float]:
    """mean, std (n - 1; NaN for one value), min, max and n of a list of numbers."""
    v = np.asarray(values, float)
    return {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else math.nan,
            "min": float(v.min()), "max": float(v.max()), "n": int(v.size)}


def cases(rows: list[dict]) -> list[dict]:
    """Per case (count, viscosity, inflow): the lubrication run's cumulative kinetic energy
    as a percentage of the Kelvin-Voigt run's (``ke_percent``: mean, std, min, max, n over
    the seeds), the suspended-clump times of both models (means [s]) and the largest budget
    residual."""
    grouped: dict[tuple, list[dict]] = {}
    for p in pairs(rows):
        grouped.setdefault(tuple(p[k] for k in CASE_KEYS), []).append(p)
    out = []
    for key, ps in sorted(grouped.items()):
        out.append({
            "count": int(key[0]), "viscosity": float(key[1]), "inflow_velocity": float(key[2]),
            "ke_percent": spread([p["ke_percent"] for p in ps]),
            "clump_time_lub": float(np.mean([p["clump_time_lub"] for p in ps])),
            "clump_time_kv": float(np.mean([p["clump_time_kv"] for p in ps])),
            "peak_clumps_lub": float(np.mean([p["peak_clumps_lub"] for p in ps])),
            "peak_clumps_kv": float(np.mean([p["peak_clumps_kv"] for p in ps])),
            "budget_residual": float(max(p["budget_residual"] for p in ps)),
            "seeds": [p[SEED_KEY] for p in ps],
        })
    return out


#: The grains count as settled once their mean height has fallen this fraction of its whole
#: fall over the run.
SETTLED_FRACTION = 0.95


def settling_time(series: dict[str, np.ndarray]) -> float:
    """The first time [s] at which the mean height of the grains in the channel has fallen
    ``SETTLED_FRACTION`` of its largest fall over the run (from the time series of run.h5:
    ``potential_energy`` over ``n_particles``, which is proportional to the mean height for
    grains of one size). The start time if they never fall."""
    t = series["time"]
    fall = series["potential_energy"][0] / series["n_particles"][0] - \
        series["potential_energy"] / np.maximum(series["n_particles"], 1.0)
    if not fall.max() > 0.0:
        return float(t[0])
    return float(t[np.argmax(fall >= SETTLED_FRACTION * fall.max())])


def cumulative_ke_after(series: dict[str, np.ndarray], t: float) -> float:
    """The time integral of the kinetic energy per grain from ``t`` to the end [J s]."""
    c = series["cumulative_ke"]
    return float(c[-1] - np.interp(t, series["time"], c))


def ci95(values) -> dict[str, float]:
    """mean, the two ends of its 95 % confidence interval (Student's t; NaN for one value),
    std (n - 1) and n of a list of numbers."""
    from scipy.stats import t as student

    v = np.asarray(values, float)
    n = int(v.size)
    mean = float(v.mean())
    if n < 2:
        return {"mean": mean, "ci95_low": math.nan, "ci95_high": math.nan, "std": math.nan,
                "n": n}
    std = float(v.std(ddof=1))
    half = float(student.ppf(0.975, n - 1)) * std / math.sqrt(n)
    return {"mean": mean, "ci95_low": mean - half, "ci95_high": mean + half, "std": std,
            "n": n}


def settled_comparison(kv: dict[str, np.ndarray], other: dict[str, np.ndarray]) -> dict:
    """One initial state run with the reference (``kv``) and another contact model
    (``other``), from their time series: the later of the two settling times
    (``settling_time`` [s]), the other's cumulative kinetic energy after it as a percentage of
    the reference's (``ke_percent_after_settling``), and the reference's share of its
    cumulative kinetic energy that accrued before it (``ke_share_before_settling``)."""
    t_s = max(settling_time(kv), settling_time(other))
    after_kv = cumulative_ke_after(kv, t_s)
    return {"settling_time": t_s,
            "ke_percent_after_settling": 100.0 * cumulative_ke_after(other, t_s) / after_kv
            if after_kv > 0.0 else math.nan,
            "ke_share_before_settling": 1.0 - after_kv / float(kv["cumulative_ke"][-1])}
