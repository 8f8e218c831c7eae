"""Sediment studies that can show a contact-model effect (``sediment_studies.toml``): set-ups
where the grains keep colliding after their release, each run with Kelvin-Voigt and with
lubricated films from the same initial states, and their comparison with confidence intervals
over the seeds.

``load`` turns the file into one sweep per study (on the matrix's [base]); ``reproduce`` runs
them beside the matrix into ``DIR/sediment_studies/NAME/``; ``rows`` reads the finished runs
back as results.json's ``sediment_studies``.
"""

from __future__ import annotations

import copy
import functools
import tomllib
from dataclasses import dataclass
from pathlib import Path

import tomli_w

from lubdem.analysis import sediment
from lubdem.analysis.energy import DISSIPATION_TERMS
from lubdem.config import ConfigError
from lubdem.sweep.spec import Point, Sweep, check_points, parse_sweep, set_path

STUDIES_FILE = "sediment_studies.toml"
#: The studies' directory in the reproduction's.
STUDIES_DIR = "sediment_studies"
#: The case every other is compared with.
REFERENCE = sediment.KV_CASE
#: The width of the 95 % confidence interval of the KE ratio the issue asks for [points].
CI_TARGET = 5.0
#: Columns of a study's sweep that name its case (with the seed: its initial state).
STUDY_KEYS = sediment.CASE_KEYS
#: A row's keys that match STUDY_KEYS.
ROW_KEYS = ("count", "viscosity", "inflow_velocity")
#: The energy budget's contact losses (summary.json's ``budget_*``), whose film / reference
#: ratio says where the energy a film saves or costs goes.
CONTACT_LOSSES = tuple(t for t in DISSIPATION_TERMS if t.endswith("_dissipation"))
#: What a row says of its case's contact (``case_settings``).
SETTINGS = ("model", "film", "wet_friction", "pair_radius", "guard")


@dataclass
class Study:
    """One study: its name, its sweep and all its points (every seed up to the mode's
    ``max_seeds``, so that a point's index never changes), the points to run so far (the
    first ``seeds``) and the mode's ``seed_batch``."""

    name: str
    sweep: Sweep
    all_points: list[Point]
    points: list[Point]
    seed_batch: int = 0

    def more_points(self, rows: list[dict]) -> list[Point]:
        """The next ``seed_batch`` seeds, every case, of each (count, viscosity, inflow) of
        this study whose ``rows`` (``summarise``) include one with a confidence interval
        ``CI_TARGET`` wide or wider; none once the sweep has no more seeds."""
        wide = {tuple(r[k] for k in ROW_KEYS) for r in rows
                if r["name"] == self.name and not r["ci95_narrow"]}
        ran = {p.index for p in self.points}
        out = []
        for group in wide:
            mine = [p for p in self.all_points
                    if tuple(p.params[k] for k in STUDY_KEYS) == group]
            done = {p.params[sediment.SEED_KEY] for p in mine if p.index in ran}
            new = sorted({p.params[sediment.SEED_KEY] for p in mine} - done)[:self.seed_batch]
            out += [p for p in mine if p.params[sediment.SEED_KEY] in new]
        return sorted(out, key=lambda p: p.index)


def _file() -> dict:
    from lubdem.reproduce import study_text

    return tomllib.loads(study_text(STUDIES_FILE))


def load(*, full: bool = False, counts=None, cases=None, seeds=None, names=None,
         settings: dict | None = None) -> list[Study]:
    """The studies of ``sediment_studies.toml``, validated, for the default or the full mode;
    ``counts``, ``cases``, ``seeds`` (a list: those seeds and no more) and ``names`` (of
    studies) replace the mode's choice and ``settings`` ({dotted path: value}) is set on every
    study last (tests shrink them so). Raises ConfigError."""
    from lubdem.reproduce import SEDIMENT_MATRIX, study_text

    data = _file()
    mode = data["modes"]["full" if full else "default"]
    counts = list(counts or mode["counts"])
    first, batch = (len(seeds), 0) if seeds else (mode["seeds"], mode["seed_batch"])
    seeds = list(seeds or range(1, mode["max_seeds"] + 1))
    chosen = list(cases or mode["cases"])
    known = {c["name"]: c for c in data["cases"]}
    bad = [c for c in chosen if c not in known]
    if bad or REFERENCE not in chosen:
        raise ConfigError(f"sediment studies: cases {chosen} must include '{REFERENCE}' and "
                          f"name only {', '.join(known)}")
    base = tomllib.loads(study_text(SEDIMENT_MATRIX))["base"]
    out = []
    for st in data["studies"]:
        if names is not None and st["name"] not in names:
            continue
        cfg = copy.deepcopy(base)
        for path, value in {**data.get("set", {}), **st["set"], **(settings or {})}.items():
            set_path(cfg, path, copy.deepcopy(value), where=f"study '{st['name']}'")
        sweep_data = {"sweep": {"combine": "product"}, "base": cfg,
                      "vary": {"scenario.count": counts, **st["vary"], "run.seed": seeds},
                      "cases": [known[c] for c in chosen]}
        source = (f"# The sediment study '{st['name']}' (lubdem's {STUDIES_FILE}) with every "
                  "seed its mode may run; alone: lubdem sweep sweep.toml --out DIR\n"
                  + tomli_w.dumps(sweep_data))
        sweep = parse_sweep(sweep_data, source=source)
        every = sweep.points()
        check_points(every)
        out.append(Study(st["name"], sweep, every,
                         [p for p in every if p.params[sediment.SEED_KEY] in seeds[:first]],
                         batch))
    return out


def case_settings(contact: dict) -> dict:
    """A case's model, film, wet friction, pair radius and guard, from its contact table."""
    model = contact["model"]
    return dict(zip(SETTINGS, (model, model.removeprefix("lubrication_"),
                               contact.get("wet_friction", contact.get("friction")),
                               contact.get("pair_radius", "reduced"),
                               bool(contact.get("guard", False)))))


def pairs(study: str, table: dict[str, list], run_root: Path, contacts: dict) -> list[dict]:
    """One entry per initial state and lubricated case of one study's finished points (a
    ``read_results`` table; run directories under ``run_root``; ``contacts``: case -> its
    contact table): the case keys, the seed, the case's settings (``case_settings``), the KE
    ratio of the whole run and after settling (``analysis.sediment.settled_comparison``), the
    film's contact losses (all of ``CONTACT_LOSSES``, and friction alone) as percentages of
    the reference's, and the larger budget residual of the two runs."""
    from lubdem.io import read_series

    @functools.cache  # the reference's run is paired with every other case of its seed
    def series(run_dir: str) -> dict:
        return read_series(run_root / run_dir / "run.h5")

    out = []
    for key, kv, case, other in sediment.paired_runs(sediment.table_rows(table), REFERENCE,
                                                     STUDY_KEYS):
        settled = sediment.settled_comparison(series(kv["run_dir"]), series(other["run_dir"]))
        out.append({"name": study, "case": case, **case_settings(contacts[case]),
                    **dict(zip((*STUDY_KEYS, sediment.SEED_KEY), key)),
                    "ke_percent": 100.0 * other["cumulative_ke"] / kv["cumulative_ke"],
                    **settled,
                    "contact_loss_percent": 100.0 * _losses(other) / _losses(kv),
                    "friction_loss_percent": 100.0 * other["budget_friction_dissipation"] /
                    kv["budget_friction_dissipation"],
                    "budget_residual": max(abs(kv["budget_relative_residual"]),
                                           abs(other["budget_relative_residual"]))})
    return out


def _losses(run: dict) -> float:
    return sum(run[f"budget_{t}"] for t in CONTACT_LOSSES)


def summarise(pair_list: list[dict]) -> list[dict]:
    """results.json's ``sediment_studies``: one row per study, case and (count, viscosity,
    inflow), with the KE ratio [%] of the whole run (``ke_percent``) and after settling
    (``ke_percent_after_settling``) as mean and 95 % confidence interval over the seeds, the
    same for the contact losses (``contact_loss_percent``, ``friction_loss_percent``), the
    case's film settings, the mean settling time [s], the reference's mean share of KE before
    settling and the largest budget residual."""
    grouped: dict[tuple, list[dict]] = {}
    for p in pair_list:
        grouped.setdefault((p["name"], *(p[k] for k in STUDY_KEYS), p["case"]), []).append(p)
    rows = []
    for (name, count, viscosity, inflow, case), ps in grouped.items():
        ke = sediment.ci95([p["ke_percent"] for p in ps])
        rows.append({
            "name": name, "case": case, "count": int(count), "viscosity": float(viscosity),
            "inflow_velocity": float(inflow),
            **{k: ps[0][k] for k in SETTINGS},
            "seeds": [p[sediment.SEED_KEY] for p in ps],
            "ke_percent": ke,
            "ke_percent_after_settling": sediment.ci95(
                [p["ke_percent_after_settling"] for p in ps]),
            **{k: sediment.ci95([p[k] for p in ps])
               for k in ("contact_loss_percent", "friction_loss_percent")},
            "ci95_narrow": bool(ke["ci95_high"] - ke["ci95_low"] < CI_TARGET),
            "settling_time": float(sum(p["settling_time"] for p in ps) / len(ps)),
            "ke_share_before_settling": float(
                sum(p["ke_share_before_settling"] for p in ps) / len(ps)),
            "budget_residual": float(max(p["budget_residual"] for p in ps)),
        })
    return rows


def study_dirs(studies_dir: Path) -> list[Path]:
    """The study directories under ``studies_dir`` that have a results.csv, by name."""
    return sorted(path.parent for path in Path(studies_dir).glob("*/results.csv"))


def rows(studies_dir: Path) -> list[dict]:
    """``summarise`` over every study directory under ``studies_dir`` that has results."""
    from lubdem.sweep.results import read_results

    found = []
    for path in study_dirs(studies_dir):
        spec = tomllib.loads((path / "sweep.toml").read_text(encoding="utf-8"))
        contacts = {c["name"]: c["contact"] for c in spec["cases"]}
        found += pairs(path.name, read_results(path), path, contacts)
    return summarise(found)

