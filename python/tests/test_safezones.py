"""The Python package against the harness's own files: loading and its errors, a run's
DataFrame against the runs.csv the same run writes, a Python strategy's rows against the Rust
example's committed ones, a trace, and the model evaluations against independent references.

Run from anywhere: `python -m pytest python/tests` (after `pip install ./python`)."""

import json
import math
import runpy
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import safezones

ROOT = Path(__file__).resolve().parents[2]
TABLE2 = ROOT / "experiments/table2.toml"


def cells(frame: pd.DataFrame) -> list:
    """The header and every row, each cell a Python value: None for an empty one (read_csv
    reads NaN), a number as float (read_csv reads a column of whole numbers as integers),
    except the seed (a u64, exact only as an integer)."""
    def value(column, v):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return None
        if hasattr(v, "item"):
            v = v.item()
        if isinstance(v, (int, float)) and not isinstance(v, bool) and column != "seed":
            return float(v)
        return v
    rows = frame.to_dict("split")
    return [list(frame.columns)] + [[value(c, v) for c, v in zip(frame.columns, row)] for row in rows["data"]]


def assert_same(ours: pd.DataFrame, theirs: pd.DataFrame, what: str = ""):
    a, b = cells(ours), cells(theirs)
    assert a[0] == b[0], f"{what}: columns differ"
    assert len(a) == len(b), f"{what}: {len(a) - 1} rows against {len(b) - 1}"
    for i, (x, y) in enumerate(zip(a[1:], b[1:])):
        diff = [(c, p, q) for c, p, q in zip(a[0], x, y) if p != q]
        assert not diff, f"{what}: row {i}: (column, ours, theirs) {diff}"


def read_csv(path) -> pd.DataFrame:
    """A CSV of the harness as pandas reads it, approach names as text (they may be digits)."""
    return pd.read_csv(path, dtype={"approach": str, "first": str, "second": str})


def table2_with(text_from: str, text_to: str, tmp_path: Path) -> Path:
    text = TABLE2.read_text()
    assert text_from in text, "experiments/table2.toml changed shape"
    text = text.replace(text_from, text_to).replace('"../', f'"{ROOT}/')
    path = tmp_path / "table2-edited.toml"
    path.write_text(text)
    return path


def test_load_gives_the_experiment_of_the_file():
    e = safezones.load(TABLE2)
    assert (e.name, e.simulations, e.approaches, e.is_sweep) == ("table2", 100, ["1", "2", "3"], False)
    sweep = safezones.load(ROOT / "experiments/sweep-reaction-time.toml")
    assert sweep.is_sweep and len(sweep.points) > 1
    assert set(sweep.points[0]) == {"supervisor.reaction_time_s"}


def test_an_invalid_value_is_an_exception_naming_the_file_the_key_and_what_is_allowed(tmp_path):
    bad = table2_with("reaction_time_s = 0.005", "reaction_time_s = 1e300", tmp_path)
    with pytest.raises(safezones.SafezonesError) as caught:
        safezones.load(bad)
    e = caught.value
    assert isinstance(e, ValueError)
    assert e.file == str(bad) and e.key == "supervisor.reaction_time_s"
    assert "0 < reaction_time_s <= 1 s" in e.message and e.message in str(e)


def test_a_file_that_does_not_parse_or_exist_names_the_file():
    with pytest.raises(safezones.SafezonesError) as caught:
        safezones.load(ROOT / "experiments/no-such-file.toml")
    assert caught.value.file.endswith("no-such-file.toml") and caught.value.key is None
    assert "cannot read" in str(caught.value)


def test_an_unknown_strategy_lists_the_known_ones(tmp_path):
    bad = table2_with('strategy = "tentative"', 'strategy = "tentativ"', tmp_path)
    with pytest.raises(safezones.SafezonesError) as caught:
        safezones.load(bad)
    assert caught.value.key == "approach[1].strategy" and "optimal, tentative" in caught.value.message


def test_a_runs_dataframe_equals_the_runs_csv_of_the_same_run(tmp_path):
    e = safezones.load(TABLE2)
    written = safezones.run(e, simulations=2, out=tmp_path / "out")
    in_memory = safezones.run(e, simulations=2, threads=1)
    assert e.simulations == 100, "simulations= applies to that call only"
    from_csv = read_csv(tmp_path / "out/runs.csv")
    assert list(written.columns) == list(from_csv.columns)
    assert len(written) == 2 * 3
    assert_same(written, from_csv, "written")
    assert_same(in_memory, from_csv, "in memory")
    # The committed Table 2 rows of the same simulations (the seed of a task does not depend on
    # how many are run).
    committed = read_csv(ROOT / "results/table2/runs.csv")
    assert_same(written, committed[committed.sim < 2], "committed")


def test_summary_and_paired_are_the_tables_the_harness_writes(tmp_path):
    e = safezones.load(TABLE2)
    runs = safezones.run(e, simulations=5, out=tmp_path / "out")
    for table, name in [(safezones.summary(runs), "summary.csv"), (safezones.paired(runs), "paired.csv")]:
        written = read_csv(tmp_path / "out" / name)
        assert_same(table[list(written.columns)], written, name)
    # From a runs.csv read with pandas as well, its approach names read as numbers.
    again = safezones.summary(pd.read_csv(tmp_path / "out/runs.csv"))
    assert_same(again, safezones.summary(runs), "summary of read_csv")


# The overhead benchmark's strategy: `fixed-time` in Python, the paper's stop at t_s,wc with
# undirected zones at every tick.
Trivial = runpy.run_path(str(ROOT / "python/bench/decision_overhead.py"))["FixedTimePy"]


def test_the_python_example_strategy_gives_the_rust_examples_rows_to_the_byte(tmp_path):
    example = runpy.run_path(str(ROOT / "examples/python/own_strategy.py"))
    e = safezones.load(TABLE2)
    e.add_approach("speed", example["SpeedTime"])
    assert e.approaches == ["1", "2", "3", "speed"]
    safezones.run(e, simulations=3, out=tmp_path / "out")
    ours = (tmp_path / "out/runs.csv").read_text().splitlines()
    rust = (ROOT / "results/own-strategy/runs.csv").read_text().splitlines()
    assert ours[0] == rust[0]
    # The Rust example's rows of the same three tasks, every approach, byte for byte.
    rust_rows = [line for line in rust[1:] if int(line.split(",")[0]) < 3]
    assert len(ours) - 1 == len(rust_rows) == 12
    assert ours[1:] == rust_rows


def test_a_python_strategy_named_in_a_file_runs_on_the_same_tasks(tmp_path):
    safezones.register(Trivial.name, Trivial)
    assert Trivial.name in safezones.strategies()
    file = table2_with('name = "2"\nstrategy = "tentative"\n[approach.params]\ncandidates = 10',
                       f'name = "wc"\nstrategy = "{Trivial.name}"', tmp_path)
    e = safezones.load(file)
    runs = safezones.run(e, simulations=2)
    wc = runs[runs.approach == "wc"]
    assert list(wc.strategy) == [Trivial.name] * 2 and set(wc.status) == {"ok"}
    assert (wc.ts_rms_s == 0.4).all(), "every stop at t_s,wc"
    # Traced on the caller's own thread, the Python strategy decides the same run.
    tr = safezones.trace(e, sim=0, approach="wc")
    assert len(tr) == round(wc.t_time_s.iloc[0] / 0.001) and set(tr.ts_s.dropna()) == {0.4}
    # The other approaches' rows are Table 2's.
    committed = read_csv(ROOT / "results/table2/runs.csv")
    for a in ["1", "3"]:
        assert_same(runs[runs.approach == a], committed[(committed.sim < 2) & (committed.approach == a)], a)


class Raises:
    name = "raises"

    def decide(self, ctx):
        raise ZeroDivisionError("on purpose")


class KeepsContext:
    name = "keeps-context"
    kept = []

    def decide(self, ctx):
        KeepsContext.kept.append(ctx)
        return Trivial().decide(ctx)


def test_a_strategy_that_raises_fails_closed_and_a_kept_context_is_dead():
    e = safezones.load(TABLE2)
    e.add_approach("raises", Raises)
    e.add_approach("keeps", KeepsContext)
    runs = safezones.run(e, simulations=1)
    raised = runs[runs.approach == "raises"].iloc[0]
    assert raised.status == "diverged" and "ZeroDivisionError" in raised.diverged_cause
    assert math.isnan(raised.t_time_s), "no metric of a run that broke"
    assert runs[runs.approach == "keeps"].iloc[0].status == "ok"
    with pytest.raises(RuntimeError, match="valid only during"):
        KeepsContext.kept[0].stop_start()


def test_bad_strategy_parameters_are_refused_with_the_approach_key():
    example = runpy.run_path(str(ROOT / "examples/python/own_strategy.py"))
    e = safezones.load(TABLE2)
    with pytest.raises(safezones.SafezonesError) as caught:
        e.add_approach("speed", example["SpeedTime"], {"peak_factor": -1.0})
    e = caught.value
    assert e.key == "params" and "peak_factor" in e.message, "the Python argument, not the file's key"
    assert str(e).startswith("add_approach('speed', 'speed-time', params): ") and "approach[" not in str(e)


def test_a_trace_is_the_runs_time_series():
    e = safezones.load(TABLE2)
    tr = safezones.trace(e, sim=0, approach="1")
    joints = [f"{p}{i}" for p in ["q_rad_", "qd_rad_", "dq_radps_", "tau_nm_"] for i in range(1, 8)]
    assert list(tr.columns) == ["t_s", *joints, "rsz_m_1", "rsz_m_2", "rsz_m_3", "rsz_m_4", "ts_s", "mode",
                                "human_x_m", "human_y_m", "human_z_m", "human_heading_rad", "path_speed"]
    committed = read_csv(ROOT / "results/table2/runs.csv")
    t_time = committed[(committed.sim == 0) & (committed.approach == "1")].t_time_s.item()
    # One row per 1 ms plant step from t = 0 up to the step at which T-TIME is reached.
    assert np.allclose(np.diff(tr.t_s), 0.001) and tr.t_s.iloc[0] == 0.0
    assert len(tr) == round(t_time / 0.001), (len(tr), t_time)
    assert set(tr["mode"]) <= {"tracking", "stopping", "stopped", "restarting"} and "stopped" in set(tr["mode"])
    assert np.isfinite(tr[joints].to_numpy()).all()


def test_rnea_matches_the_independent_reference_cases():
    e = safezones.load(TABLE2)
    cases = json.loads((ROOT / "tests/data/panda_dynamics_cases.json").read_text())["cases"]
    assert len(cases) == 10
    for c in cases:
        tau = e.rnea(c["q"], c["dq"], c["ddq"])
        np.testing.assert_allclose(tau, c["tau"], rtol=0, atol=1e-9)
        rigid = e.rnea(c["q"], c["dq"], c["ddq"], friction=False)
        np.testing.assert_allclose(rigid, c["tau_rigid"], rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="one per joint"):
        e.rnea([0.0] * 6, [0.0] * 7, [0.0] * 7)


def test_capsules_of_robot_and_human():
    e = safezones.load(TABLE2)
    robot = e.robot_capsules([0.0] * 7)
    assert robot.shape == (4, 7)
    np.testing.assert_array_equal(robot[:, 6], [0.085, 0.085, 0.060, 0.065])
    robot_names, human_names = e.capsule_names()
    assert len(robot_names) == 4 and len(human_names) == 6
    # The human keeps within v_h: no capsule end point moves faster than 1.6 m/s between
    # samples 1 ms apart over a lap.
    ts = np.arange(0.0, 20.0, 0.001)
    ends = np.array([e.human_capsules(t)[:, :6] for t in ts]).reshape(len(ts), 6, 2, 3)
    speed = np.linalg.norm(np.diff(ends, axis=0), axis=-1) / 0.001
    assert e.human_capsules(0.0).shape == (6, 7)
    assert speed.max() <= 1.6 * 1.001, speed.max()
