"""The rotating drum (``scenarios.drum``): the angle estimator on beds of known slope, its
config errors, and (slow) a steady dynamic angle of repose that the surface itself shows."""

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from lubdem import runner
from lubdem.config import ConfigError, parse_config
from lubdem.io.h5 import frame_count, read_frame
from lubdem.scenarios.drum import surface_angle

EXAMPLE = Path(__file__).parents[1] / "examples" / "rotating_drum.toml"
DOWN, SIDE = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])


def _segment(theta_deg: float, fill: float, radius: float = 0.03, n: int = 200_000):
    """Uniform points of the part of a disc of ``radius`` (axis y) below a chord tilted by
    theta, rising towards +x, at the height that fills the fraction ``fill`` of it."""
    rng = np.random.default_rng(5)
    r, phi = radius * np.sqrt(rng.random(n)), 2 * np.pi * rng.random(n)
    x = np.column_stack([r * np.cos(phi), rng.random(n) * 0.01, r * np.sin(phi)])
    t = math.radians(theta_deg)
    height = x[:, 2] * math.cos(t) - x[:, 0] * math.sin(t)  # across the tilted chord
    keep = height <= np.quantile(height, fill)
    return x[keep]


@pytest.mark.parametrize("theta, fill", [(0.0, 0.5), (25.0, 0.3), (38.0, 0.5), (-20.0, 0.6)])
def test_the_surface_angle_of_a_tilted_segment_is_its_chord_s(theta, fill):
    x = _segment(theta, fill)
    angle = surface_angle(np.ones(x.shape[0]), x, [0.0, 0.0, 0.0], DOWN, SIDE)
    assert angle == pytest.approx(theta, abs=0.3)


def test_a_drum_that_does_not_turn_is_refused_in_one_line():
    data = tomllib.loads(EXAMPLE.read_text())
    del data["walls"][0]["angular_velocity"]
    with pytest.raises((ConfigError, ValueError)) as err:
        parse_config(data)
    assert "no cylinder named 'drum' with an angular_velocity" in str(err.value)
    assert "\n" not in str(err.value)


def _surface_fit_angle(x: np.ndarray, radius: float) -> float:
    """The free surface's angle [deg] straight from the grains, rising towards -x (the side
    the example's drum, turning about +y, lifts): the highest centre in each of 10 bins across
    the middle 60 % of the drum's width, fit by a line."""
    edges = np.linspace(-0.6 * radius, 0.6 * radius, 11)
    tops = [(x[(x[:, 0] >= a) & (x[:, 0] < b), 0].mean(),
             x[(x[:, 0] >= a) & (x[:, 0] < b), 2].max()) for a, b in zip(edges, edges[1:])]
    u, z = np.array(tops).T
    return -math.degrees(math.atan(np.polyfit(u, z, 1)[0]))


@pytest.mark.slow
def test_the_example_drum_reaches_a_steady_angle_that_its_surface_shows(tmp_path):
    """The example: the angle's halves agree to 2 degrees and spread less than 3 degrees;
    the surface's own slope (top grains, in every frame from measure_from on) agrees with
    the estimate to 1.5 degrees on average (measured: 24.07 against 24.06 degrees, frames
    scattered by 1.9 degrees)."""
    text = EXAMPLE.read_text()
    cfg = parse_config(tomllib.loads(text))
    out = tmp_path / "run"
    runner.run_config(cfg, out, config_text=text, progress=False)
    s = json.loads((out / "summary.json").read_text())
    assert s["repose_angle_first_half"] == pytest.approx(s["repose_angle_second_half"], abs=2)
    assert s["repose_angle_std"] < 3.0 and 1e-4 < s["froude_number"] < 1e-2
    frames = [read_frame(out / "run.h5", k) for k in range(frame_count(out / "run.h5"))]
    direct = [_surface_fit_angle(f["position"], 0.03) for t, f in frames
              if t >= cfg.scenario.measure_from]
    assert len(direct) > 20
    assert np.mean(direct) == pytest.approx(s["dynamic_repose_angle"], abs=1.5)
