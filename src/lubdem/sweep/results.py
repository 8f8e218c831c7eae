"""``results.csv`` of a sweep: one row per point, its parameters and its summary scalars.

Columns, in order: ``point`` (index), ``run_dir`` (relative to the sweep directory), the varied
parameters (``case`` and the dotted config keys, in the sweep file's order), ``status``
(``ok``, ``failed`` or ``pending``), ``error`` (the failure's message), then every scalar of
the points' ``summary.json`` files, sorted by name. Values that are tables or lists are written
as JSON.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np

from lubdem.io.files import replace_atomic

FIXED = ("point", "run_dir")
STATUS = ("status", "error")


def _cell(value) -> str:
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True)
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, np.integer):
        return str(int(value))
    return str(value)


def write_results(path: Path, param_columns: list[str], rows: list[dict]) -> None:
    """Write ``rows`` (point, run_dir, params, status, error, summary) atomically."""
    scalars = sorted({k for r in rows for k, v in r.get("summary", {}).items()
                      if isinstance(v, (int, float, str, bool, np.generic)) or v is None}
                     - set(FIXED) - set(STATUS) - set(param_columns))
    header = [*FIXED, *param_columns, *STATUS, *scalars]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        summary = r.get("summary", {})
        w.writerow([_cell(r["point"]), r["run_dir"], *(_cell(r["params"][c]) for c in param_columns),
                    r["status"], r.get("error", ""),
                    *(_cell(summary[k]) if k in summary and summary[k] is not None else ""
                      for k in scalars)])
    replace_atomic(path, lambda tmp: tmp.write_text(buf.getvalue()))


def _parse(text: str):
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        pass
    if text[:1] in "[{":
        try:
            return json.loads(text)
        except json.JSONDecodeError:
            pass
    return text


def read_results(path: str | Path) -> dict[str, list]:
    """``results.csv`` (or the sweep directory holding it) as a table: column -> values, with
    numbers, booleans and JSON cells decoded and empty cells as None. Feeds straight into
    ``pandas.DataFrame`` if you have it."""
    path = Path(path)
    if path.is_dir():
        path = path / "results.csv"
    with path.open(newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        table = {name: [] for name in header}
        for row in reader:
            for name, text in zip(header, row):
                table[name].append(_parse(text))
    return table


def as_float(values) -> list[float]:
    """Numeric column with None (and non-numbers) as NaN."""
    return [float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan
            for v in values]
