"""What a decision written in Python costs: a trivial strategy in Python beside the same in
Rust (the built-in `fixed-time`: the paper's stop at t_s,wc, undirected zones), on Table 2's
tasks, read from the run's own timing output (timing.csv: the wall time of one supervisor
decision per approach, p50 and p99).

The two approaches decide the same stops, so their rows must be equal (checked); the
difference of their decision times is the Python overhead per decision: taking the GIL, the
context object, the method call, the calls back into Rust and the decision's conversion.

    python python/bench/decision_overhead.py [--simulations N] [--threads K]
"""

import argparse
import tempfile
from pathlib import Path

import pandas as pd

import safezones

ROOT = Path(__file__).resolve().parents[2]


class FixedTimePy:
    """`fixed-time` with its defaults, in Python."""

    name = "fixed-time-py"

    def decide(self, ctx):
        t_wc = ctx.params["stop_time_worst_case_s"]
        stop = ctx.stop("return-to-start", t_wc)
        return ctx.decision(stop, ctx.zone_radii(stop, directed=False), None)


def batch(simulations, threads, python):
    experiment = safezones.load(ROOT / "experiments/table2.toml")
    experiment.add_approach("fixed", "fixed-time")
    if python:
        experiment.add_approach("fixed-py", FixedTimePy)
    with tempfile.TemporaryDirectory() as out:
        runs = safezones.run(experiment, simulations=simulations, threads=threads, out=out)
        timing = pd.read_csv(Path(out) / "timing.csv", dtype={"approach": str}).set_index("approach")
    return runs, timing


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--simulations", type=int, default=100)
    parser.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    args = parser.parse_args()

    runs, timing = batch(args.simulations, 1, True)
    rust, py = runs[runs.approach == "fixed"], runs[runs.approach == "fixed-py"]
    metrics = [c for c in runs.columns if c not in ("approach", "strategy")]
    same = rust[metrics].reset_index(drop=True).equals(py[metrics].reset_index(drop=True))
    print(f"rows of fixed-time in Rust and in Python equal: {same}")
    for q in ["tick_p50_us", "tick_p99_us"]:
        r, p = timing.loc["fixed", q], timing.loc["fixed-py", q]
        print(f"decision {q[5:8]} on 1 thread: Rust {r:.1f} us, Python {p:.1f} us, overhead {p - r:.1f} us")

    # Table 2's batch (approaches 1-3 and fixed-time) with and without the Python approach
    # on all threads: the Python decisions take turns for the GIL, the Rust ones do not.
    _, without = batch(args.simulations, args.threads, False)
    _, with_py = batch(args.simulations, args.threads, True)
    threads = int(with_py.loc["all", "threads"])
    print(f"batch of {args.simulations} tasks on {threads} threads: {without.loc['all', 'run_wall_s']:.1f} s "
          f"without the Python approach, {with_py.loc['all', 'run_wall_s']:.1f} s with it "
          f"(its runs: {with_py.loc['fixed-py', 'run_wall_s']:.1f} s of run time, "
          f"fixed-time's {with_py.loc['fixed', 'run_wall_s']:.1f} s)")
    if not same:
        raise SystemExit("the Python strategy's rows differ from fixed-time's")


if __name__ == "__main__":
    main()
