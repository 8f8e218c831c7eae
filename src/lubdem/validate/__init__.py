"""``lubdem validate``: the field's standard fluid-particle benchmarks in one report.

Every case of ``cases.CASES`` is a packaged sweep file (``sweep_path(name)``; a user can run
it alone with ``lubdem sweep``). All run on one Dask cluster, resumably (a rerun keeps the
finished points), then

    DIR/<case>/          each case's sweep directory (results.csv, points/)
    DIR/figures/*.png    one figure per case
    DIR/results.json     ``cases[]``: name, quantity, reference, measured, tolerance,
                         passed (and case, tolerance_kind, note); ``passed``: all of them
    DIR/index.html       for each case: what it checks, the reference and its source,
                         lubdem's numbers beside it, the tolerance, pass or fail, the figure

``full=True`` runs the larger sets of points (each case's ``full_vary``).
"""

from __future__ import annotations

import time
import tomllib
from importlib import resources
from pathlib import Path

from lubdem.sweep.run import run_sweeps
from lubdem.sweep.spec import Point, Sweep, check_points, parse_sweep
from lubdem.validate.cases import CASES, Case, Check, compare


def sweep_path(name: str):
    """The packaged sweep file ``name`` (a Traversable: ``.read_text()``, ``str()``)."""
    return resources.files(__name__).joinpath(name)


def case_sweep(case: Case, *, full: bool = False, vary: dict | None = None
               ) -> tuple[Sweep, list[Point]]:
    """The case's sweep and its points, validated: ``full`` applies the case's
    ``full_vary`` and runs all its [[cases]] (the default: its ``default_cases``); ``vary``
    replaces more axes, and its ``"case"`` (a list of names) keeps only those of the sweep's
    [[cases]] (tests use both to shrink a case)."""
    text = sweep_path(case.sweep).read_text(encoding="utf-8")
    data = tomllib.loads(text)
    vary = dict(vary or {})
    keep = vary.pop("case", None if full else case.default_cases)
    if keep is not None:
        data["cases"] = [c for c in data["cases"] if c["name"] in keep]
    data["vary"].update({**(case.full_vary if full else {}), **vary})
    sweep = parse_sweep(data, source=text)
    points = sweep.points()
    check_points(points)
    return sweep, points


def judge(case: Case, rows: list[dict]) -> list[Check]:
    """The case's checks from its sweep rows; a point that failed is a failed check."""
    done = [r for r in rows if r["status"] == "ok"]
    failed = [compare(case.name, f"{case.name} point {r['point']}", "the run finished", None,
                      None, 0.0, note=r["error"]) for r in rows if r["status"] != "ok"]
    return [*case.evaluate(done), *failed]


def validate(out: str | Path, *, full: bool = False, workers: int | None = None,
             scheduler=None, progress: bool = True, cases=CASES,
             vary: dict[str, dict] | None = None) -> dict:
    """Run ``cases`` into ``out`` and write the report; returns results.json's content.
    ``vary`` maps a case's name to axes replaced in its sweep."""
    from lubdem.validate.report import write_report

    out = Path(out)
    t0 = time.perf_counter()
    jobs = [(case, *case_sweep(case, full=full, vary=(vary or {}).get(case.name)))
            for case in cases]
    tables = run_sweeps([(sweep, points, out / case.name) for case, sweep, points in jobs],
                        scheduler=scheduler, workers=workers, progress=progress)
    return write_report(out, [(case, rows) for (case, _, _), rows in zip(jobs, tables)],
                        mode="full" if full else "default", run_time=time.perf_counter() - t0)
