"""The wheel runs alone (issue 49): run by .ci/run from a folder outside the checkout, in a fresh
virtual environment holding only the installed wheel and its dependencies. It loads Table 2 by
name from the files the wheel carries, runs 3 simulations and compares them with the committed
rows (the path to results/table2/runs.csv is the one argument).

    python wheel_check.py /path/to/checkout/results/table2/runs.csv
"""

import sys
from pathlib import Path

import safezones

committed = Path(sys.argv[1]).resolve()
checkout = committed.parents[2]
package = Path(safezones.__file__).resolve()
assert checkout not in package.parents, f"safezones imported from the checkout: {package}"
assert not Path("experiments/table2.toml").exists(), "run this from outside the checkout"
experiment = safezones.load("table2")
assert checkout not in Path(experiment.file).resolve().parents, experiment.file
runs = safezones.run(experiment, simulations=3, progress=False)
expected = safezones.read_runs(committed).head(len(runs))
assert len(runs) == 9 and runs.equals(expected), "the rows differ from the committed ones"
print(f"wheel: {len(runs)} runs of Table 2 from {experiment.file}, the committed rows; safezones {safezones.__version__}")
