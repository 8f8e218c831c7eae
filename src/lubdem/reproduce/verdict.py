"""The report's plain answer: does any stated combination of lubdem's options reproduce the
paper's two headline numbers, St_c about 4 (``pfc2d_best``) and a cumulative kinetic energy
of 75-85 % of Kelvin-Voigt's (the matrix's cases and the sediment studies)?

Pure: it reads results.json's content (``report.headline``) and returns results.json's
``paper_verdict``.
"""

from __future__ import annotations

import math


def _gap(mean: float, band: tuple[float, float]) -> float:
    """How far [points] a mean lies outside the band (0 inside)."""
    return max(band[0] - mean, mean - band[1], 0.0)


def _pct(fraction) -> str:
    return "an unmeasured share" if fraction is None else f"{100 * fraction:.1f} %"


def ke_candidates(data: dict) -> list[dict]:
    """Every measured KE ratio the report holds, as {source, label, mean, ci95_low,
    ci95_high}: the matrix's cases (no interval: two seeds give min-max only) and the
    studies' rows."""
    out = []
    for c in data.get("sediment_cases") or []:
        out.append({"source": "matrix", "label": f"matrix, N = {c['count']}, "
                    f"{c['viscosity']:g} Pa s, {c['inflow_velocity']:g} m/s, rough film",
                    "mean": c["ke_percent"]["mean"], "ci95_low": math.nan,
                    "ci95_high": math.nan})
    for r in data.get("sediment_studies") or []:
        out.append({"source": r["name"], "label": f"{r['name']}, N = {r['count']}, "
                    f"{r['viscosity']:g} Pa s, {r['inflow_velocity']:g} m/s, {r['case']}",
                    "mean": r["ke_percent"]["mean"], "ci95_low": r["ke_percent"]["ci95_low"],
                    "ci95_high": r["ke_percent"]["ci95_high"]})
    return out


def paper_verdict(data: dict) -> dict:
    """{"critical_stokes": ..., "ke_percent": ..., "reproduced", "text": one plain
    paragraph}. A KE ratio reproduces the paper's when its mean lies in the paper's band; St_c
    when a combination of the explicit film's options gives it within ``pfc2d.MATCH_FACTOR``
    at every viscosity with one time step and no drop of it gains energy (a film that throws
    a sphere back faster than the dry contact would is not physically defensible)."""
    band = tuple(100.0 - x for x in reversed(data["paper"]["ke_reduction_percent"]))
    best = data.get("pfc2d_best") or []
    matches = [b for b in best if b["matches"]]
    defensible = [b for b in matches if b.get("energy_gain_fraction") == 0.0]
    candidates = ke_candidates(data)
    inside = [c for c in candidates if _gap(c["mean"], band) == 0.0]
    closest = min(candidates, key=lambda c: _gap(c["mean"], band), default=None)
    st = {"combinations": len(best), "reproduced": bool(defensible),
          "matching": [{k: b.get(k) for k in ("shell_ratio", "film", "guard", "dt",
                                              "energy_gain_fraction")} for b in matches]}
    ke = {"band": list(band), "measured": len(candidates), "reproduced": bool(inside),
          "inside": [c["label"] for c in inside],
          "closest": closest and {**closest, "gap": _gap(closest["mean"], band)}}
    parts = []
    if best:
        parts.append(
            f"St_c: {len(matches)} of the {len(best)} combinations of the explicit film's "
            f"options give St_c about {data['paper']['critical_stokes']:g} at every viscosity "
            "with one time step" + (": " + "; ".join(
                f"shell {m['shell_ratio']:g} r, film on {m['film']}, guard "
                f"{'on' if m['guard'] else 'off'}, dt {m['dt']:.3g} s"
                + ("" if m["energy_gain_fraction"] == 0.0 else
                   f" (but {_pct(m['energy_gain_fraction'])} of its drops gain energy)")
                for m in st["matching"]) if matches else "") + ".")
    if candidates:
        parts.append(
            f"Kinetic energy: {len(inside)} of the {len(candidates)} measured lubricated / "
            f"Kelvin-Voigt ratios (matrix cases and sediment-study rows) have a mean inside "
            f"the paper's {band[0]:g}-{band[1]:g} %"
            + (": " + "; ".join(c["label"] for c in inside) if inside else
               f"; the closest is {closest['label']} at {closest['mean']:.1f} %") + ".")
    both = st["reproduced"] and ke["reproduced"]
    if parts:
        found = [name for name, hit in (("St_c", st["reproduced"]),
                                        ("the kinetic-energy ratio", ke["reproduced"])) if hit]
        parts.append("So a stated, physically defensible combination of lubdem's options "
                     "reproduces both of the paper's numbers." if both else
                     f"So only {found[0]} is reproduced by a stated, physically defensible "
                     "combination of lubdem's options." if found else
                     "So no stated, physically defensible combination of lubdem's options "
                     "reproduces either of the paper's numbers.")
    return {"critical_stokes": st, "ke_percent": ke, "reproduced": both,
            "text": " ".join(parts)}
