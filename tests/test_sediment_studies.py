"""The sediment studies' set-up and analysis (``reproduce.sediment_studies``,
``analysis.sediment``'s settling and intervals, ``reproduce.verdict``), on synthetic series and
tables; the studies run end to end in test_reproduce."""

import math
import tomllib

import numpy as np
import pytest

from lubdem.analysis import sediment
from lubdem.config import ConfigError
from lubdem.reproduce import sediment_studies as sst
from lubdem.reproduce.verdict import paper_verdict
from lubdem.sweep.spec import parse_sweep


def _series(t_land=1.0, ke_fall=2.0, ke_bed=0.5, end=3.0, n=301):
    """Grains falling at a steady rate until t_land, then resting on the bed; the kinetic
    energy per grain is ke_fall while falling and ke_bed after (so the cumulative KE is known
    in closed form)."""
    t = np.linspace(0.0, end, n)
    height = np.where(t < t_land, 1.0 - t / t_land, 0.0)
    ke = np.where(t < t_land, ke_fall, ke_bed)
    cum = np.where(t < t_land, ke_fall * t, ke_fall * t_land + ke_bed * (t - t_land))
    return {"time": t, "potential_energy": 200 * height + 5.0, "n_particles": np.full(n, 200.0),
            "cumulative_ke": cum, "ke_per_particle": ke}


def test_settling_time_is_when_the_mean_height_has_fallen_95_percent():
    s = _series(t_land=1.0)
    assert sediment.settling_time(s) == pytest.approx(0.95, abs=0.011)  # one series step
    # Grains leaving at the outlet do not count as a fall: the mean height is per grain.
    s2 = dict(s, potential_energy=s["potential_energy"] * np.linspace(1.0, 0.5, 301),
              n_particles=s["n_particles"] * np.linspace(1.0, 0.5, 301))
    assert sediment.settling_time(s2) == pytest.approx(0.95, abs=0.011)


def test_settled_comparison_splits_the_cumulative_energy_at_the_later_settling_time():
    kv, lub = _series(t_land=1.0, ke_bed=0.5), _series(t_land=1.2, ke_bed=0.4)
    out = sediment.settled_comparison(kv, lub)
    t_s = out["settling_time"]
    assert t_s == pytest.approx(0.95 * 1.2, abs=0.011)
    # After t_s: KV is on the bed throughout, lub falls until 1.2 s then rests.
    after_kv = 0.5 * (3.0 - t_s)
    after_lub = 2.0 * (1.2 - t_s) + 0.4 * 1.8
    assert out["ke_percent_after_settling"] == pytest.approx(100 * after_lub / after_kv,
                                                             rel=1e-6)
    assert out["ke_share_before_settling"] == pytest.approx(
        1 - after_kv / (2.0 + 0.5 * 2.0), rel=1e-6)


def test_ci95_is_students_t_interval():
    ci = sediment.ci95([1.0, 2.0, 3.0])
    half = 4.302652729911275 / math.sqrt(3)  # t(0.975, 2) x std 1 / sqrt(3)
    assert ci["mean"] == 2.0 and ci["n"] == 3
    assert (ci["ci95_low"], ci["ci95_high"]) == pytest.approx((2 - half, 2 + half))
    one = sediment.ci95([5.0])
    assert one["mean"] == 5.0 and math.isnan(one["ci95_low"]) and math.isnan(one["std"])


def test_the_studies_share_the_matrix_base_and_run_alone_from_their_sweep_file():
    from lubdem.reproduce import SEDIMENT_MATRIX, study_text

    studies = sst.load()
    mode = tomllib.loads(study_text(sst.STUDIES_FILE))["modes"]["default"]
    base = tomllib.loads(study_text(SEDIMENT_MATRIX))["base"]
    assert {s.name for s in studies} == {"tall_channel", "moving_bed"}
    for st in studies:
        n = len(mode["cases"]) * len(mode["counts"]) * mode["seeds"]
        assert len(st.points) == n
        assert st.sweep.columns[0] == "case" and st.sweep.columns[-1] == "run.seed"
        cfg = st.points[0].config
        assert cfg["materials"] == base["materials"] and cfg["fluid"]["density"] == 1000.0
        assert cfg["run"]["output_interval"] == 0.5
        # The sweep.toml a study writes gives the same points (fingerprints) when run alone.
        again = parse_sweep(tomllib.loads(st.sweep.source)).points()
        assert [p.fingerprint for p in again] == [p.fingerprint for p in st.points]
    tall = next(s for s in studies if s.name == "tall_channel")
    assert tall.points[0].config["scenario"]["channel_height"] == 0.25
    full = sst.load(full=True)
    assert {p.params["scenario.count"] for p in full[0].points} == {200, 300, 400}


def test_a_study_refuses_unknown_cases_and_a_missing_reference():
    with pytest.raises(ConfigError, match="must include 'kelvin_voigt'"):
        sst.load(cases=["rough"])
    with pytest.raises(ConfigError, match="name only"):
        sst.load(cases=["kelvin_voigt", "dry"])


def test_study_rows_pair_each_film_with_kelvin_voigt_of_the_same_seed(tmp_path, monkeypatch):
    """Two seeds, two films: each row's ratio is the mean over its seeds' pairs."""
    cum = {("kelvin_voigt", 1): 10.0, ("kelvin_voigt", 2): 20.0, ("rough", 1): 9.0,
           ("rough", 2): 16.0, ("pfc2d", 1): 10.0, ("pfc2d", 2): 22.0}
    table = {k: [] for k in ("status", "scenario", "case", "scenario.count", "fluid.viscosity",
                             "scenario.inflow_velocity", "run.seed", "run_dir", "cumulative_ke",
                             "budget_relative_residual", "budget_friction_dissipation",
                             "budget_dashpot_dissipation", "budget_lubrication_dissipation")}
    for (case, seed), c in cum.items():
        # Losses: friction c / 10, dashpot 1 (KV) or lubrication 1 (the films).
        lub = 0.0 if case == "kelvin_voigt" else 1.0
        for k, v in zip(table, ("ok", "sediment_transport", case, 200, 0.025, 0.3, seed,
                                f"points/{case}{seed}", c, 1e-6, c / 10, 1.0 - lub, lub)):
            table[k].append(v)
    series = {f"points/{case}{seed}": _series(ke_fall=c / 3.0, ke_bed=c / 3.0)
              for (case, seed), c in cum.items()}
    monkeypatch.setattr("lubdem.io.read_series", lambda path: series[
        f"{path.parent.parent.name}/{path.parent.name}"])
    contacts = {"kelvin_voigt": {"model": "kelvin_voigt", "friction": 0.4},
                "rough": {"model": "lubrication_rough", "wet_friction": 0.1},
                "pfc2d": {"model": "lubrication_pfc2d", "wet_friction": 0.4, "guard": True,
                          "pair_radius": "sphere"}}
    rows = sst.summarise(sst.pairs("tall", table, tmp_path, contacts))
    by_case = {r["case"]: r for r in rows}
    assert set(by_case) == {"rough", "pfc2d"}
    rough, pfc = by_case["rough"], by_case["pfc2d"]
    assert rough["ke_percent"]["mean"] == pytest.approx((90.0 + 80.0) / 2)
    assert pfc["ke_percent"]["mean"] == pytest.approx((100.0 + 110.0) / 2)
    # A uniform KE rate: the ratio after settling equals the whole run's.
    assert rough["ke_percent_after_settling"]["mean"] == pytest.approx(85.0, rel=1e-9)
    assert (rough["film"], rough["wet_friction"], rough["pair_radius"]) == ("rough", 0.1,
                                                                            "reduced")
    assert (pfc["film"], pfc["guard"], pfc["pair_radius"]) == ("pfc2d", True, "sphere")
    assert rough["seeds"] == [1, 2] and not rough["ci95_narrow"]  # 90 and 80: CI +-63
    # Seed 1: friction 0.9 / 1.0, all losses 1.9 / 2.0; seed 2: 1.6 / 2.0 and 2.6 / 3.0.
    assert rough["friction_loss_percent"]["mean"] == pytest.approx((90.0 + 80.0) / 2)
    assert rough["contact_loss_percent"]["mean"] == pytest.approx(
        (100 * 1.9 / 2.0 + 100 * 2.6 / 3.0) / 2)


def _data(studies, best=()):
    return {"paper": {"critical_stokes": 4.0, "ke_reduction_percent": [15.0, 25.0]},
            "pfc2d_best": list(best), "sediment_cases": [], "sediment_studies": studies}


def _row(mean, case="rough"):
    return {"name": "tall_channel", "count": 200, "viscosity": 0.025, "inflow_velocity": 0.3,
            "case": case, "ke_percent": {"mean": mean, "ci95_low": mean - 1,
                                         "ci95_high": mean + 1}}


def test_the_verdict_finds_a_ratio_in_the_papers_band_and_names_the_closest_otherwise():
    v = paper_verdict(_data([_row(99.0), _row(83.0, "paper")]))
    assert v["ke_percent"]["reproduced"] and not v["critical_stokes"]["reproduced"]
    assert v["ke_percent"]["inside"] == ["tall_channel, N = 200, 0.025 Pa s, 0.3 m/s, paper"]
    assert not v["reproduced"] and "So only the kinetic-energy ratio is reproduced" in v["text"]
    v = paper_verdict(_data([_row(99.0), _row(90.0, "paper")]))
    assert not v["ke_percent"]["reproduced"]
    assert v["text"].endswith("reproduces either of the paper's numbers.")
    assert v["ke_percent"]["closest"]["gap"] == pytest.approx(5.0)
    assert "the closest is tall_channel, N = 200, 0.025 Pa s, 0.3 m/s, paper at 90.0 %" in \
        v["text"]
    match = {"shell_ratio": 0.1, "film": "approach", "guard": True, "dt": 1e-6,
             "matches": True, "energy_gain_fraction": 0.0}
    v = paper_verdict(_data([_row(80.0)], [match]))
    assert v["reproduced"] and "reproduces both" in v["text"]
    # A match whose drops gain energy is named but does not count.
    v = paper_verdict(_data([_row(80.0)], [{**match, "guard": False,
                                            "energy_gain_fraction": 0.04}]))
    assert not v["critical_stokes"]["reproduced"] and "(but 4.0 % of its drops gain" in v["text"]


def test_the_full_mode_adds_seeds_only_where_an_interval_is_too_wide():
    """--full starts with five seeds and adds five for a count whose row is too wide; the
    indices of the points already run stay (so finished points are reused)."""
    tall = next(s for s in sst.load(full=True) if s.name == "tall_channel")
    assert {p.params["run.seed"] for p in tall.points} == {1, 2, 3, 4, 5}
    assert len(tall.points) == 6 * 3 * 5 and len(tall.all_points) == 6 * 3 * 20
    row = {"name": "tall_channel", "count": 300, "viscosity": 0.025, "inflow_velocity": 0.3,
           "ci95_narrow": False}
    rows = [row, {**row, "count": 200, "ci95_narrow": True},
            {**row, "name": "moving_bed", "count": 400}]
    more = tall.more_points(rows)
    assert {(p.params["scenario.count"], p.params["run.seed"]) for p in more} == {
        (300, s) for s in range(6, 11)}
    assert len(more) == 6 * 5  # every case, the reference too
    tall.points += more
    assert {p.params["run.seed"] for p in tall.more_points(rows)} == set(range(11, 16))
    tall.points = list(tall.all_points)
    assert tall.more_points(rows) == []  # max_seeds reached
    # The default mode never adds seeds.
    (default,) = [s for s in sst.load() if s.name == "tall_channel"]
    assert default.more_points(rows) == [] and len(default.points) == len(default.all_points)


def test_reproduce_runs_more_seeds_until_the_intervals_are_narrow(tmp_path, monkeypatch):
    """The orchestration of --full, with the runs stubbed: the first round runs seeds 1-5,
    a wide row asks for 6-10 of its count, a narrow one ends the loop."""
    import lubdem.reproduce as rep

    calls = []
    monkeypatch.setattr(rep, "run_sweeps", lambda jobs, **kw: calls.append(
        {str(out): {p.params.get("run.seed") for p in points} for _, points, out in jobs}))
    answers = iter([[{"name": "tall_channel", "count": 200, "viscosity": 0.025,
                      "inflow_velocity": 0.3, "ci95_narrow": False}], []])
    monkeypatch.setattr(sst, "rows", lambda path: next(answers))
    monkeypatch.setattr("lubdem.reproduce.pfc2d.run_study", lambda *a, **k: None)
    monkeypatch.setattr("lubdem.reproduce.report.write_report", lambda *a, **k: {})
    rep.reproduce(tmp_path, full=True)
    first, second = calls
    assert first[str(tmp_path / "sediment_studies" / "tall_channel")] == {1, 2, 3, 4, 5}
    assert second == {str(tmp_path / "sediment_studies" / "tall_channel"): set(range(1, 11))}
