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


def pairs(rows: list[dict]) -> list[dict]:
    """One entry per (case, seed) that has both models: the case keys, the seed, and the
    ratios lubrication / Kelvin-Voigt in percent of the cumulative kinetic energy
    (``ke_percent``) and of the suspended-clump time (time integral of the count of
    suspended clumps; ``clump_time_lub``, ``clump_time_kv`` [s])."""
    by_key: dict[tuple, dict[str, dict]] = {}
    for r in rows:
        key = tuple(r[k] for k in (*CASE_KEYS, SEED_KEY))
        by_key.setdefault(key, {})[r["case"]] = r
    out = []
    for key, runs in sorted(by_key.items()):
        if KV_CASE not in runs or LUB_CASE not in runs:
            continue
        kv, lub = runs[KV_CASE], runs[LUB_CASE]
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
