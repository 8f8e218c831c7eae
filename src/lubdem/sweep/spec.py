"""The sweep file: a base config and the parameters to vary (format fixed; see docs/sweeps.md).

    [sweep]
    base = "drop_test.toml"     # the base config, relative to this file (or an inline [base])
    combine = "product"         # "product": every combination of the axes; "zip": i-th with i-th

    [vary]                      # one axis per config key, written as a dotted path
    "fluid.viscosity" = [0.001, 0.01]                                   # a list of values
    "scenario.drop_height" = { start = 1e-4, stop = 0.1, num = 12, scale = "log" }  # a range
    "materials[0].density" = { start = 2000.0, stop = 3000.0, step = 500.0 }        # a range

    [[cases]]                   # optional: one more axis; each case sets several keys together
    name = "rough"              # its label (column `case` of results.csv)
    contact = { model = "lubrication_rough", restitution = 0.97, ... }   # a table replaces

A key path names a config key as in error messages: tables by name, list items by index
(``particles[0].radius``). A table value replaces the whole table at that path. Ranges include
their ends: ``num`` values spaced linearly (``scale = "linear"``, the default) or
geometrically (``"log"``), or ``start``, ``start + step``, ... up to ``stop``.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lubdem.config import ConfigError, Config, parse_config

_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*$")
_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")
SWEEP_KEYS = {"sweep", "vary", "cases", "base"}


@dataclass
class Point:
    """One run of a sweep: its index, its label values and the full config mapping."""

    index: int
    params: dict  # column name -> value (varied keys by dotted path, and ``case``)
    config: dict  # the base config with this point's values set
    parsed: Config | None = field(default=None, repr=False)

    @property
    def name(self) -> str:
        return f"p{self.index:04d}"

    @property
    def fingerprint(self) -> str:
        """Hash of the point's full config: a finished point is reused only if it matches."""
        text = json.dumps(self.config, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass
class Sweep:
    base: dict
    axes: list[tuple[str, list]]  # (column name, values); the cases axis is named "case"
    combine: str
    case_settings: dict[str, dict]  # case name -> {dotted path: value}
    source: str = ""

    @property
    def columns(self) -> list[str]:
        return [name for name, _ in self.axes]

    def points(self) -> list[Point]:
        """Every point in order (the last axis varies fastest under ``product``)."""
        values = [vals for _, vals in self.axes]
        combos = itertools.product(*values) if self.combine == "product" else zip(*values)
        points = []
        for k, combo in enumerate(combos):
            cfg = copy.deepcopy(self.base)
            params = {}
            for (name, _), value in zip(self.axes, combo):
                params[name] = value
                settings = self.case_settings[value] if name == "case" else {name: value}
                for path, v in settings.items():
                    set_path(cfg, path, copy.deepcopy(v), where=f"point {k}")
            points.append(Point(k, params, cfg))
        return points


def set_path(data: dict, path: str, value, *, where: str = "") -> None:
    """Set ``value`` at a dotted key path (``a.b``, ``a[0].b``) in nested dicts and lists."""
    parts = split_path(path)
    node = data
    for depth, part in enumerate(parts[:-1]):
        node = _child(node, part, parts[: depth + 1], path, where, create=True)
    last = parts[-1]
    if isinstance(last, int):
        _child(node, last, parts, path, where, create=False)  # checks the index exists
    elif not isinstance(node, dict):
        raise ConfigError(f"{where}: '{path}': {_show(parts[:-1])} is not a table")
    node[last] = value


def _child(node, part, prefix, path, where, create):
    if isinstance(part, int):
        if not isinstance(node, list) or part >= len(node):
            raise ConfigError(f"{where}: '{path}': the base config has no {_show(prefix)}")
        return node[part]
    if not isinstance(node, dict):
        raise ConfigError(f"{where}: '{path}': {_show(prefix[:-1])} is not a table")
    if part not in node:
        if not create:
            raise ConfigError(f"{where}: '{path}': the base config has no {_show(prefix)}")
        node[part] = {}
    return node[part]


def _show(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out or "(top level)"


def split_path(path: str) -> list:
    pieces = path.split(".")
    if not path or not all(_KEY.match(p) for p in pieces):
        raise ConfigError(f"'{path}' is not a config key path (like 'fluid.viscosity' or "
                          "'particles[0].radius')")
    return [int(i) if i else name for piece in pieces for name, i in _PART.findall(piece)]


def expand_values(key: str, spec) -> list:
    """The values of one axis: a non-empty list, or a range table (see the module doc)."""
    where = f"vary.'{key}'"
    if isinstance(spec, list):
        if not spec:
            raise ConfigError(f"{where}: the list of values is empty")
        return spec
    if not isinstance(spec, dict):
        raise ConfigError(f"{where}: give a list of values or a range table "
                          "{start, stop, num[, scale]} or {start, stop, step}")
    allowed = {"start", "stop", "num", "step", "scale"}
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise ConfigError(f"{where}: unknown range key '{unknown[0]}'; allowed: "
                          f"{', '.join(sorted(allowed))}")
    for k in ("start", "stop"):
        if not isinstance(spec.get(k), (int, float)) or isinstance(spec.get(k), bool):
            raise ConfigError(f"{where}: the range needs a number '{k}'")
    start, stop = float(spec["start"]), float(spec["stop"])
    if ("num" in spec) == ("step" in spec):
        raise ConfigError(f"{where}: give exactly one of 'num' or 'step'")
    scale = spec.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise ConfigError(f"{where}.scale = {scale!r}: allowed values are 'linear', 'log'")
    if "num" in spec:
        num = spec["num"]
        if not isinstance(num, int) or isinstance(num, bool) or num < 1:
            raise ConfigError(f"{where}.num = {num!r}: must be a whole number >= 1")
        if scale == "log":
            if start <= 0 or stop <= 0:
                raise ConfigError(f"{where}: a log range needs start and stop > 0")
            return [float(v) for v in np.geomspace(start, stop, num)]
        return [float(v) for v in np.linspace(start, stop, num)]
    step = spec["step"]
    if scale != "linear":
        raise ConfigError(f"{where}: 'step' ranges are linear; use 'num' with scale = 'log'")
    if not isinstance(step, (int, float)) or isinstance(step, bool) or step == 0 or (
            (stop - start) / step < 0):
        raise ConfigError(f"{where}.step = {step!r}: must be non-zero and lead from start "
                          "to stop")
    n = int(math.floor((stop - start) / step * (1 + 1e-12) + 1e-9)) + 1
    return [start + k * step for k in range(n)]


def parse_sweep(data: dict, base_dir: Path = Path("."), source: str = "") -> Sweep:
    """Validate a sweep mapping (as read from TOML). Raises ConfigError."""
    unknown = sorted(set(data) - SWEEP_KEYS)
    if unknown:
        raise ConfigError(f"sweep file: unknown top-level key '{unknown[0]}'; allowed: "
                          f"{', '.join(sorted(SWEEP_KEYS))}")
    head = data.get("sweep", {})
    if not isinstance(head, dict):
        raise ConfigError("sweep file: [sweep] must be a table")
    bad = sorted(set(head) - {"base", "combine"})
    if bad:
        raise ConfigError(f"sweep.{bad[0]}: unknown key; allowed: base, combine")
    if ("base" in head) == ("base" in data):
        raise ConfigError("sweep file: give the base config as sweep.base = \"FILE.toml\" "
                          "or as an inline [base] table (exactly one)")
    if "base" in data:
        base = data["base"]
        if not isinstance(base, dict):
            raise ConfigError("sweep file: [base] must be a table")
    else:
        path = base_dir / str(head["base"])
        try:
            base = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ConfigError(f"sweep.base: {path}: no such config file") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"sweep.base: {path}: invalid TOML: {exc}") from None
    if isinstance(base.get("plugins"), list):  # relative to the base config's folder
        from lubdem.config import resolve_plugins

        base = {**base, "plugins": resolve_plugins(
            base["plugins"], base_dir if "base" in data else path.parent)}
    folder = base_dir if "base" in data else path.parent
    if isinstance(base.get("walls"), list):  # mesh files likewise
        base = {**base, "walls": [
            {**w, "file": str((folder / w["file"]).resolve())}
            if isinstance(w, dict) and isinstance(w.get("file"), str) else w
            for w in base["walls"]]}
    combine = head.get("combine", "product")
    if combine not in ("product", "zip"):
        raise ConfigError(f"sweep.combine = {combine!r}: allowed values are 'product', 'zip'")
    vary = data.get("vary", {})
    if not isinstance(vary, dict):
        raise ConfigError("sweep file: [vary] must be a table of key = values")
    axes = []
    for key, spec in vary.items():
        split_path(key)
        axes.append((key, expand_values(key, spec)))
    cases = data.get("cases", [])
    case_settings: dict[str, dict] = {}
    if cases:
        if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
            raise ConfigError("sweep file: write cases as [[cases]] tables")
        for k, case in enumerate(cases):
            name = case.get("name")
            if not isinstance(name, str) or not name:
                raise ConfigError(f"cases[{k}]: needs a name (a non-empty string)")
            if name in case_settings:
                raise ConfigError(f"cases[{k}]: duplicate case name '{name}'")
            settings = {p: v for p, v in case.items() if p != "name"}
            for p in settings:
                split_path(p)
                if p in vary:
                    raise ConfigError(f"cases[{k}]: '{p}' is also an axis in [vary]")
            case_settings[name] = settings
        axes.insert(0, ("case", list(case_settings)))
    if not axes:
        raise ConfigError("sweep file: nothing to vary: add a [vary] key or [[cases]]")
    if combine == "zip" and len({len(v) for _, v in axes}) > 1:
        sizes = ", ".join(f"{n} has {len(v)}" for n, v in axes)
        raise ConfigError(f"sweep.combine = 'zip' needs axes of equal length ({sizes})")
    return Sweep(base, axes, combine, case_settings, source)


def load_sweep(path: str | Path) -> tuple[Sweep, list[Point]]:
    """Read a sweep file and validate every point's config up front. Raises ConfigError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such sweep file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: invalid TOML: {exc}") from None
    sweep = parse_sweep(data, path.parent, text)
    points = sweep.points()
    check_points(points)
    return sweep, points


def check_points(points: list[Point]) -> None:
    """Validate every point's config up front (sets ``Point.parsed``). Raises ConfigError
    naming the point."""
    for pt in points:
        try:
            pt.parsed = parse_config(pt.config)
        except ConfigError as exc:
            label = ", ".join(f"{k} = {v!r}" for k, v in pt.params.items())
            raise ConfigError(f"point {pt.index} ({label}): {exc}") from None
