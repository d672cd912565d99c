"""The package behaves like Python (issue 49): Ctrl-C stops a batch with the finished rows and
resume completes it, progress reaches Python, a strategy instance per run, settable seed and
timeout, errors in Python's terms, a raising decide's traceback, what a strategy sees, reprs,
read_runs' dtypes.

Run from anywhere: `python -m pytest python/tests` (after `pip install ./python`)."""

import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

import safezones

ROOT = Path(__file__).resolve().parents[2]
TABLE2 = ROOT / "experiments/table2.toml"
COMMITTED = ROOT / "results/table2/runs.csv"

# A child that runs a batch and reports how it ended: "interrupted N" or "finished N".
CHILD = textwrap.dedent("""
    import signal, sys, time
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import safezones
    exp = safezones.load(sys.argv[1])
    if sys.argv[3] == "hang":
        class Hang:
            name = "hang"
            def decide(self, ctx):
                while True:
                    pass
        exp.add_approach("h", Hang)
    out = None if sys.argv[2] == "-" else sys.argv[2]
    print("started", flush=True)
    try:
        runs = safezones.run(exp, simulations=int(sys.argv[4]), out=out, force=True, progress=False)
        print("finished", len(runs), flush=True)
    except safezones.Interrupted as e:
        print("interrupted", len(e.runs), flush=True)
""")


def interrupt_child(tmp_path: Path, out: str, mode: str, simulations: int, wait_for) -> tuple:
    """Starts the child, sends SIGINT once `wait_for()` holds, and returns (its last line, the
    seconds it took to exit after the signal)."""
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    child = subprocess.Popen([sys.executable, str(script), str(TABLE2), out, mode, str(simulations)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "started"
    deadline = time.time() + 60
    while not wait_for() and time.time() < deadline:
        time.sleep(0.1)
    assert child.poll() is None, "the batch ended before it could be interrupted"
    sent = time.time()
    child.send_signal(signal.SIGINT)
    try:
        stdout, stderr = child.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        child.kill()
        pytest.fail("the batch went on more than 10 s after Ctrl-C")
    took = time.time() - sent
    assert child.returncode == 0, stderr
    assert "panicked" not in stderr, stderr
    return stdout.strip().splitlines()[-1], took


def test_ctrl_c_stops_a_batch_into_a_folder_and_resume_completes_it_to_the_byte(tmp_path):
    out = tmp_path / "out"
    partial = out / "runs.partial.csv"
    rows = lambda: sum(1 for _ in open(partial)) - 1 if partial.exists() else 0
    line, took = interrupt_child(tmp_path, str(out), "plain", 20, lambda: rows() >= 6)
    assert took < 5, f"{took:.1f} s from Ctrl-C to exit"
    kind, n = line.split()
    assert kind == "interrupted" and int(n) >= 6
    assert rows() == int(n), "the finished rows are the ones runs.partial.csv keeps"
    assert not (out / "runs.csv").exists(), "an interrupted folder has no runs.csv"
    exp = safezones.load(TABLE2)
    runs = safezones.run(exp, simulations=20, out=out, resume=True, progress=False)
    assert len(runs) == 60
    # Simulation i's rows depend on (seed, i) only: the first 20 tasks' rows of Table 2.
    committed = COMMITTED.read_text().splitlines(keepends=True)
    assert (out / "runs.csv").read_text() == "".join(committed[:61])


def test_ctrl_c_stops_a_batch_in_memory_and_a_decide_that_hangs(tmp_path):
    started = time.time()
    line, took = interrupt_child(tmp_path, "-", "plain", 100, lambda: time.time() - started > 4)
    assert took < 5 and line.startswith("interrupted"), (line, took)
    started = time.time()
    line, took = interrupt_child(tmp_path, "-", "hang", 100, lambda: time.time() - started > 4)
    assert took < 5 and line.startswith("interrupted"), (line, took)


def test_resume_needs_a_folder():
    with pytest.raises(safezones.SafezonesError) as caught:
        safezones.run(safezones.load(TABLE2), simulations=1, resume=True)
    assert caught.value.key == "resume"


def test_progress_reaches_a_callback_and_sys_stderr(monkeypatch, capsys):
    exp = safezones.load(TABLE2)
    seen = []
    safezones.run(exp, simulations=2, progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1] == (6, 6), seen
    assert all(t == 6 for _, t in seen) and [d for d, _ in seen] == sorted({d for d, _ in seen})
    try:
        import tqdm  # noqa: F401
    except ImportError:
        pass
    else:
        safezones.run(exp, simulations=2)
        assert "6/6" in capsys.readouterr().err, "tqdm's bar on sys.stderr"
    for name in ("tqdm", "tqdm.auto"):
        monkeypatch.setitem(sys.modules, name, None)  # as if tqdm were not installed
    safezones.run(exp, simulations=2)
    assert "progress: 6/6 runs" in capsys.readouterr().err
    safezones.run(exp, simulations=2, progress=False)
    assert capsys.readouterr().err == ""


class Counting:
    """Counts its instances and the ticks each sees."""

    name = "counting"
    made = []

    def __init__(self, gain: float = 1.0):
        self.gain, self.ticks = gain, 0
        Counting.made.append(self)

    def decide(self, ctx):
        self.ticks += 1
        return ctx.decide_as("optimal")


def test_a_fresh_strategy_instance_per_run():
    exp = safezones.load(TABLE2)
    exp.add_approach("c", Counting, {"gain": 2.0})
    Counting.made.clear()
    for _ in range(2):
        runs = safezones.run(exp, simulations=3, progress=False)
    used = [c for c in Counting.made if c.ticks > 0]
    assert len(used) == 6, f"{len(used)} instances decided 6 runs"
    assert all(c.gain == 2.0 for c in Counting.made)
    ours, paper = runs[runs.approach == "c"], runs[runs.approach == "1"]
    assert list(ours.t_time_s) == list(paper.t_time_s), "the same decisions as (1) on the same tasks"


def test_seed_and_timeout_are_settable_and_nothing_else_is(tmp_path):
    exp = safezones.load(TABLE2)
    assert exp.seed == 2022
    base = safezones.run(exp, simulations=1, progress=False)
    exp.seed = 7
    seven = safezones.run(exp, simulations=1, progress=False)
    edited = tmp_path / "seed7.toml"
    edited.write_text(TABLE2.read_text().replace("seed = 2022", "seed = 7").replace('"../', f'"{ROOT}/'))
    from_file = safezones.run(safezones.load(edited), simulations=1, progress=False)
    assert list(seven.seed) == list(from_file.seed) != list(base.seed)
    assert list(seven.t_time_s) == list(from_file.t_time_s) != list(base.t_time_s)
    exp.timeout_s = 5.0
    assert exp.timeout_s == 5.0
    short = safezones.run(exp, simulations=1, progress=False)
    assert (short.status == "timeout").all(), "no Table 2 task ends within 5 s"
    with pytest.raises(safezones.SafezonesError) as caught:
        exp.timeout_s = 1e6
    assert caught.value.key == "timeout_s" and "at most" in caught.value.message
    with pytest.raises(AttributeError, match="no attribute 'simulation'"):
        exp.simulation = 3
    with pytest.raises(AttributeError, match="read-only"):
        exp.name = "other"
    with pytest.raises(safezones.SafezonesError) as caught:
        exp.simulations = 0
    assert caught.value.key == "simulations" and "--" not in str(caught.value)


def test_errors_speak_python(tmp_path):
    with pytest.raises(FileNotFoundError) as caught:
        safezones.load(tmp_path / "missing.toml")
    assert isinstance(caught.value, safezones.SafezonesError) and "missing.toml" in str(caught.value)
    bad = tmp_path / "bad.toml"
    bad.write_text(TABLE2.read_text().replace("[supervisor]", "[supervisor]\nreaction_tme_s = 1.0"))
    with pytest.raises(safezones.SafezonesError) as caught:
        safezones.load(bad)
    assert caught.value.key == "reaction_tme_s", str(caught.value)
    exp = safezones.load(TABLE2)
    out = tmp_path / "out"
    safezones.run(exp, simulations=1, out=out, progress=False)
    with pytest.raises(safezones.SafezonesError) as caught:
        safezones.run(exp, simulations=1, out=out, progress=False)
    e = caught.value
    assert e.key == "out" and "force=True" in e.message and "resume=True" in e.message and "--" not in str(e)


class Raises:
    name = "raises-here"

    def decide(self, ctx):
        return helper_that_fails(ctx)


def helper_that_fails(ctx):
    return {}["missing"]


def test_a_raising_decide_leaves_its_traceback_and_no_rust_backtrace(tmp_path):
    script = tmp_path / "raise.py"
    script.write_text(textwrap.dedent(f"""
        import safezones, sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_behaviour import Raises
        exp = safezones.load({str(TABLE2)!r})
        exp.add_approach("r", Raises)
        runs = safezones.run(exp, simulations=1, progress=False)
        print(runs[runs.approach == "r"].diverged_cause.iloc[0])
    """))
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "panicked" not in done.stderr and "backtrace" not in done.stderr, done.stderr
    cause = done.stdout.strip()
    assert "KeyError" in cause and "helper_that_fails" in cause and "test_behaviour.py" in cause, cause


class Looks:
    """Records what it sees at its first tick."""

    name = "looks"
    seen = {}

    def decide(self, ctx):
        if not Looks.seen:
            Looks.seen.update(time=ctx.time_s, human=ctx.human_capsules(), robot=ctx.robot_capsules(),
                              dof=ctx.dof, decision=ctx.decide_as("optimal"))
        return ctx.decide_as("optimal")


def test_a_strategy_sees_the_human_the_robot_and_the_time():
    exp = safezones.load(TABLE2)
    exp.add_approach("l", Looks)
    Looks.seen.clear()
    safezones.run(exp, simulations=1, progress=False)
    seen = Looks.seen
    assert seen["time"] == 0.0
    assert len(seen["human"]) == 6 and len(seen["robot"]) == 4
    # At the first tick the perceived human is the human at t = 0 (perfect perception).
    assert seen["human"] == [list(r) for r in exp.human_capsules(0.0)]
    assert all(len(r) == 7 and r[6] > 0 for r in seen["human"] + seen["robot"])
    d = seen["decision"]
    assert repr(d).startswith("<safezones.Decision t_s=") and "radii_m=[" in repr(d)


def test_version_and_read_runs_dtypes():
    assert safezones.__version__ == safezones._native.__version__ and safezones.__version__.count(".") == 2
    committed = safezones.read_runs(COMMITTED)
    fresh = safezones.run(safezones.load(TABLE2), simulations=2, progress=False)
    assert list(committed.columns) == list(fresh.columns)
    assert dict(committed.dtypes) == dict(fresh.dtypes)
    assert (committed.approach == "1").sum() == 100 and (fresh.approach == "1").sum() == 2
    assert committed.head(6).equals(fresh), "the first two tasks read back as run() gives them"
    assert len(safezones.read_runs(COMMITTED.parent)) == 300


def test_a_shipped_experiment_loads_by_name(tmp_path, monkeypatch):
    monkeypatch.setenv("SAFEZONES_DATA", str(tmp_path / "data"))
    assert "table2" in safezones.experiments() and "identify-contract/stage5" in safezones.experiments()
    by_name = safezones.load("table2")
    assert Path(by_name.file).is_relative_to(tmp_path / "data")
    assert by_name.approaches == safezones.load(TABLE2).approaches
    runs = safezones.run(by_name, simulations=1, progress=False)
    assert runs.equals(safezones.read_runs(COMMITTED).head(3))
    written = (tmp_path / "data").iterdir().__next__()
    assert (written / "robots/panda.toml").read_bytes() == (ROOT / "robots/panda.toml").read_bytes()
    with pytest.raises(FileNotFoundError):
        safezones.load("table3")
