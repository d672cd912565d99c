"""A stopping strategy written in Python, run on Table 2's tasks beside approaches (1)-(3).

The strategy is examples/own_strategy.rs's `speed-time`, line for line: a glide stop (every
joint brakes monotonically to rest) timed by the robot's speed, T = 1.5 max_i |dq_i| / ddq_max,i,
clamped to [t_s,min, t_s,wc] and lengthened in 10 ms steps until it meets the torque and joint
limits (eq. 7); the zones are sized for that stop, directed at the human (eq. 9). Its rows
equal the Rust example's to the byte (python/tests/test_safezones.py checks it).

    python examples/python/own_strategy.py [--simulations N] [--threads K] [--out DIR]
"""

import argparse
from pathlib import Path

import safezones

ROOT = Path(__file__).resolve().parents[2]


class SpeedTime:
    """The glide stop timed by the robot's speed and acceleration limits."""

    name = "speed-time"

    def __init__(self, peak_factor: float = 1.5):
        if not (peak_factor > 0.0 and peak_factor != float("inf")):
            raise ValueError(f"key `peak_factor`: is {peak_factor}, allowed: a finite value > 0")
        self.peak_factor = peak_factor

    def decide(self, ctx: safezones.Context) -> safezones.Decision:
        params = ctx.params
        t_min, t_wc = params["stop_time_min_s"], params["stop_time_worst_case_s"]
        _, dq, _ = ctx.stop_start()
        ddq_max = ctx.limits["ddq_max"]
        need = max([0.0] + [abs(v) / a for v, a in zip(dq, ddq_max)])
        t_s = min(max(self.peak_factor * need, t_min), t_wc)
        feasible = ctx.feasible_in("glide", t_s)
        while not feasible and t_s < t_wc:
            t_s = min(t_s + 0.01, t_wc)
            feasible = ctx.feasible_in("glide", t_s)
        stop = ctx.stop("glide", t_s)
        return ctx.decision(stop, ctx.zone_radii(stop, directed=True), feasible)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--simulations", type=int, default=None, help="tasks (default: the file's 100)")
    parser.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    parser.add_argument("--out", default="runs/own-strategy-python", help="results folder (overwritten)")
    args = parser.parse_args()

    experiment = safezones.load(ROOT / "experiments/table2.toml")
    # The same approach name and strategy name as the Rust example, so the rows compare as they are.
    experiment.add_approach("speed", SpeedTime)
    runs = safezones.run(experiment, simulations=args.simulations, threads=args.threads, out=args.out, force=True)

    means = runs[runs.status == "ok"].groupby("approach", sort=False)[["t_time_s", "r_idle_pct", "r_stops", "ts_rms_s"]]
    print(f"{len(runs)} runs; results in {args.out}\n")
    print("mean over the ok runs:")
    print(means.mean().to_string(float_format=lambda v: f"{v:.3f}"))
    pairs = safezones.paired(runs)
    ours = pairs[(pairs["first"] == "1") & (pairs["second"] == "speed") & pairs.metric.isin(["t_time_s", "r_stops"])]
    print("\npaired, (1) - (speed), task by task:")
    print(ours[["metric", "n", "mean_diff", "ci_lo", "ci_hi", "first_better"]].to_string(index=False))


if __name__ == "__main__":
    main()
