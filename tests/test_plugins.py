"""A user's contact model from a plugin file, without editing lubdem: from the CLI in a fresh
process (against the Hertz closed forms), and through the generic checks."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "plugin_collision.toml"
PLUGIN = ROOT / "examples" / "plugins" / "hertz_constant_damping.py"


@pytest.mark.slow  # (31 s, compiling its own loop; test_guide runs a plugin from the CLI too)
def test_plugin_model_runs_from_the_cli_and_matches_hertz(tmp_path):
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "lubdem.cli", "run", str(EXAMPLE), "--out",
                          str(out), "--quiet"], capture_output=True, text=True, timeout=900,
                         cwd=tmp_path)  # the plugin's path is relative to the config
    assert res.returncode == 0, res.stderr
    s = json.loads((out / "summary.json").read_text())
    # The example's rubber spheres: E = 5e7 Pa, nu = 0.45, r = 1 mm, 1200 kg/m^3, 0.2 m/s.
    e_star = 1 / (2 * (1 - 0.45**2) / 5e7)
    m_eff = 4 / 3 * math.pi * 1e-9 * 1200 / 2
    t_c = 2.86827 * (m_eff**2 / (0.5e-3 * e_star**2 * 0.2)) ** 0.2
    assert s["restitution"] == pytest.approx(1.0, abs=1e-4)  # no damping: elastic
    assert s["contact_time"] == pytest.approx(t_c, rel=5e-3)  # dt = t_c / 209


CHECKS = """
import sys
from lubdem import testing
from lubdem.contact import registry
registry.load_plugins([{plugin!r}])
model = registry.get("hertz_constant_damping")
testing.check_model(model, {tmp!r}, plugins=[{plugin!r}])
print("checked", [m.name for m in registry.models()])
"""


@pytest.mark.slow
def test_plugin_model_passes_the_generic_checks(tmp_path):
    res = subprocess.run([sys.executable, "-c", CHECKS.format(plugin=str(PLUGIN),
                                                             tmp=str(tmp_path))],
                         capture_output=True, text=True, timeout=1500, env=dict(os.environ))
    assert res.returncode == 0, res.stderr[-3000:]
    assert "hertz_constant_damping" in res.stdout


ENTRY_POINT_CHECK = """
from lubdem.config import parse_config
cfg = parse_config({"run": {"duration": 1e-4},
                    "materials": [{"name": "rubber", "density": 1200.0, "youngs_modulus": 5e7,
                                   "poisson_ratio": 0.45}],
                    "contact": {"model": "hertz_constant_damping"},
                    "particles": [{"material": "rubber", "layout": "list", "radius": 1e-3,
                                   "positions": [[0, 0, 0]]}]})
print("parsed", cfg.contact.model)
"""


def test_an_installed_package_registers_its_model_through_the_entry_point(tmp_path):
    """A package that declares the entry point ``lubdem.contact_models`` (here the example
    plugin as an installed distribution: its dist-info on the path) is found without a
    config's ``plugins``: ``lubdem models`` lists it and a config can name it."""
    package = tmp_path / "lubdem_ep_demo"
    package.mkdir()
    (package / "__init__.py").write_text(PLUGIN.read_text())
    info = tmp_path / "lubdem_ep_demo-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: lubdem-ep-demo\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[lubdem.contact_models]\nhertz_constant_damping = lubdem_ep_demo:MODEL\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    res = subprocess.run([sys.executable, "-m", "lubdem.cli", "models"], capture_output=True,
                         text=True, timeout=300, env=env, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "hertz_constant_damping" in [line.split()[0] for line in res.stdout.splitlines()]
    res = subprocess.run([sys.executable, "-c", ENTRY_POINT_CHECK], capture_output=True,
                         text=True, timeout=300, env=env, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "parsed hertz_constant_damping" in res.stdout
    # Without the package on the path (nor in the working directory) the name is unknown.
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    res = subprocess.run([sys.executable, "-c", ENTRY_POINT_CHECK], capture_output=True,
                         text=True, timeout=300, cwd=elsewhere)
    assert res.returncode != 0 and "hertz_constant_damping" in res.stderr
