"""safezones from Python: experiments, runs as pandas DataFrames, stopping strategies in Python.

    import safezones
    exp = safezones.load("experiments/table2.toml")
    runs = safezones.run(exp, simulations=10)          # one row per (simulation, approach)
    safezones.summary(runs); safezones.paired(runs)     # summary.csv's and paired.csv's tables
    safezones.trace(exp, sim=5, approach="1")            # one run's time series

A strategy is any object with ``decide(ctx)`` returning ``ctx.decision(...)``; register a
factory for it by name (``safezones.register("mine", Mine)``) and add it beside the file's
approaches (``exp.add_approach("m", "mine", {"param": 1.0})``) or name it in an experiment file
loaded afterwards. It runs on exactly the tasks of the other approaches. The factory is called
once per run (``factory(**params)``; and once when the approach is added, to check the
parameters), so whatever an instance keeps stays within its run. Its
decisions take the GIL one at a time; the built-in approaches run on every thread meanwhile.

Ctrl-C stops a batch: no run starts after it, the runs in flight are dropped and ``Interrupted`` (a
KeyboardInterrupt) carries the finished rows; with ``out=`` they are also in the folder's
runs.partial.csv and ``run(..., out=..., resume=True)`` completes it.
"""

from __future__ import annotations

import errno
import functools
import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, TypeVar, Union, cast

import numpy as np
import pandas as pd

from . import _native
from ._native import Context, Decision, Stop
from ._native import Experiment as _NativeExperiment

__version__: str = _native.__version__

__all__ = [
    "Context",
    "Decision",
    "Experiment",
    "Interrupted",
    "SafezonesError",
    "SafezonesFileNotFoundError",
    "Stop",
    "__version__",
    "experiments",
    "load",
    "paired",
    "read_runs",
    "register",
    "run",
    "strategies",
    "summary",
    "trace",
]


class SafezonesError(ValueError):
    """An input the harness refuses.

    ``file`` is the file concerned, ``key`` the dotted key (None for a file that does not
    parse or cannot be read) and ``message`` the value found and what is allowed; ``str(e)``
    is the whole message, as the command line prints it.
    """

    def __init__(self, text: str, file: Optional[str] = None, key: Optional[str] = None,
                 message: Optional[str] = None):
        super().__init__(text)
        self.file = file
        self.key = key
        self.message = message


class SafezonesFileNotFoundError(SafezonesError, FileNotFoundError):
    """A file the harness needs does not exist (``except FileNotFoundError`` catches it)."""

    def __init__(self, text: str, file: Optional[str] = None, key: Optional[str] = None,
                 message: Optional[str] = None):
        SafezonesError.__init__(self, text, file, key, message)
        self.errno, self.strerror, self.filename = errno.ENOENT, message, file

    def __str__(self) -> str:
        return str(self.args[0])


class Interrupted(KeyboardInterrupt):
    """A batch stopped by Ctrl-C. ``runs`` holds the rows of the runs that finished (as
    ``run`` returns them); the runs in flight were dropped. With ``out=`` the rows are also in
    the folder's runs.partial.csv: ``run(exp, out=..., resume=True)`` completes the batch."""

    def __init__(self, text: str, runs: pd.DataFrame):
        super().__init__(text)
        self.runs = runs


# The command line's names in the library's messages, and the Python arguments they are.
_ARGUMENTS = {
    "--out": "out",
    "--simulations": "simulations",
    "--threads": "threads",
    "--force": "force=True",
    "--resume": "resume=True",
    "experiment.seed": "seed",
    "experiment.timeout_s": "timeout_s",
}


def _pythonic(text: Optional[str]) -> Optional[str]:
    if text is None:
        return None
    for flag, arg in _ARGUMENTS.items():
        if flag.startswith("--"):
            text = text.replace(f"key `{flag}`", f"argument `{arg}`").replace(flag, arg)
    return text


def _error(args: tuple, python_keys: bool) -> SafezonesError:
    text, file, key, message, kind = args
    if key is not None and key.startswith("--"):
        key = _ARGUMENTS[key].split("=")[0] if key in _ARGUMENTS else key[2:]
        text, message = _pythonic(text), _pythonic(message)
    elif python_keys and key in _ARGUMENTS:
        key = _ARGUMENTS[key]
    cls = SafezonesFileNotFoundError if kind == "not-found" else SafezonesError
    return cls(text, file or None, key, message)


_F = TypeVar("_F", bound=Callable[..., Any])


def _translating(f: _F, python_keys: bool) -> _F:
    @functools.wraps(f)
    def call(*args: Any, **kwargs: Any) -> Any:
        try:
            return f(*args, **kwargs)
        except _native.Error as e:
            raise _error(e.args, python_keys) from None

    return cast(_F, call)


def _translated(f: _F) -> _F:
    """Raises the library's errors as SafezonesError (FileNotFoundError for a missing file)."""
    return _translating(f, python_keys=False)


def _setter(f: _F) -> _F:
    """_translated for an attribute's setter: the error's key is the attribute's name."""
    return _translating(f, python_keys=True)


# The dtype pandas gives a column of text (str in pandas 3, object before), also given to a
# text column that holds no value (all None): a runs.csv without a fault reads as one with.
_TEXT_DTYPE = pd.Series(["text"]).dtype
_TEXT_COLUMNS = {"approach", "strategy", "status", "fault_reason", "diverged_cause", "first", "second",
                 "metric", "better"}


def _frame(columns: Any) -> pd.DataFrame:
    return pd.DataFrame({name: pd.Series(values, dtype=_TEXT_DTYPE) if name in _TEXT_COLUMNS else values
                         for name, values in columns})


class Experiment:
    """An experiment file, loaded and validated (``load``): one experiment or a sweep.

    ``simulations``, ``seed`` and ``timeout_s`` may be set; any other attribute is read-only,
    and an unknown one raises AttributeError.
    """

    __slots__ = ("_native",)
    _native: _NativeExperiment

    def __init__(self, native: _NativeExperiment):
        object.__setattr__(self, "_native", native)

    def __setattr__(self, name: str, value: Any) -> None:
        prop = getattr(type(self), name, None)
        if not isinstance(prop, property):
            raise AttributeError(f"Experiment has no attribute {name!r}; settable: simulations, seed, timeout_s")
        if prop.fset is None:
            raise AttributeError(f"Experiment.{name} is read-only; settable: simulations, seed, timeout_s")
        prop.fset(self, value)

    name = property(lambda self: self._native.name, doc="The experiment's name.")
    file = property(lambda self: self._native.file, doc="The experiment file.")
    is_sweep = property(lambda self: self._native.is_sweep, doc="Whether the file has a [sweep].")
    approaches = property(lambda self: self._native.approaches, doc="The approaches' names, in order.")
    points = property(lambda self: self._native.points,
                      doc="A sweep's points: one dict of the swept values each (empty otherwise).")

    @property
    def simulations(self) -> int:
        """Simulations per approach (per point of a sweep)."""
        return self._native.simulations

    @simulations.setter
    @_setter
    def simulations(self, n: int) -> None:
        if isinstance(n, bool) or not isinstance(n, int):
            raise TypeError(f"simulations: {n!r}; allowed: an int")
        self._native.simulations = n

    @property
    def seed(self) -> int:
        """The master seed: simulation i's task depends on (seed, i) only."""
        return self._native.seed

    @seed.setter
    @_setter
    def seed(self, seed: int) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed: {seed!r}; allowed: an int of at least 0")
        self._native.seed = seed

    @property
    def timeout_s(self) -> float:
        """Simulated time after which an unfinished run is a timeout [s]."""
        return self._native.timeout_s

    @timeout_s.setter
    @_setter
    def timeout_s(self, t: float) -> None:
        self._native.timeout_s = float(t)

    @_translated
    def add_approach(self, name: str, strategy: Any, params: Optional[dict] = None) -> None:
        """Adds an approach after the file's, run on the same tasks.

        ``strategy`` is a strategy's name (built-in or registered), or a class (or factory)
        with a ``name`` attribute, which is registered under that name first.
        """
        if not isinstance(strategy, str):
            factory = strategy
            strategy = getattr(factory, "name", None)
            if not isinstance(strategy, str):
                raise TypeError("strategy: a name, or a class with a `name` attribute")
            register(strategy, factory)
        try:
            self._native.add_approach(name, strategy, params or {})
        except _native.Error as e:
            text, file, key, message, kind = e.args
            if key is not None and key.startswith("approach[") and key.endswith("].params"):
                # Added in code, not in the file: name the call and its argument.
                text = f"add_approach({name!r}, {strategy!r}, params): {message}"
                raise SafezonesError(text, file or None, "params", message) from None
            raise _error(e.args, False) from None

    def rnea(self, q: Sequence[float], dq: Sequence[float], ddq: Sequence[float], *,
             gravity: bool = True, friction: bool = True, point: Optional[int] = None) -> np.ndarray:
        """Joint torques of eq. (8) [N m] that give ddq at (q, dq): inverse dynamics."""
        return np.array(self._native.rnea(list(map(float, q)), list(map(float, dq)), list(map(float, ddq)),
                                          gravity, friction, point))

    def robot_capsules(self, q: Sequence[float], *, point: Optional[int] = None) -> np.ndarray:
        """The robot's capsules at q: one row (a_x, a_y, a_z, b_x, b_y, b_z, radius) [m] each."""
        return np.array(self._native.robot_capsules(list(map(float, q)), point))

    def human_capsules(self, t: float, *, point: Optional[int] = None) -> np.ndarray:
        """The human's six capsules at time t [s], rows as robot_capsules, in the base frame."""
        return np.array(self._native.human_capsules(float(t), point))

    def capsule_names(self, *, point: Optional[int] = None) -> tuple:
        """(robot capsule names, human capsule names), in the rows' order."""
        return self._native.capsule_names(point)

    def __repr__(self) -> str:
        return repr(self._native)


def _shipped_root() -> Path:
    """The shipped robots, humans and experiments, written out from the extension once per
    version and contents (under $SAFEZONES_DATA, else $XDG_CACHE_HOME/safezones or
    ~/.cache/safezones), so that an installed wheel needs no checkout."""
    files = _native.bundled()
    digest = hashlib.sha256(b"".join(n.encode() + b"\0" + d for n, d in files)).hexdigest()[:16]
    base = Path(os.environ.get("SAFEZONES_DATA")
                or Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "safezones")
    root = base / f"{__version__}-{digest}"
    if not (root / ".complete").exists():
        base.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=base, prefix=".partial-"))
        for name, data in files:
            target = tmp / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        (tmp / ".complete").write_text("")
        try:
            os.rename(tmp, root)
        except OSError:  # another process wrote it first
            shutil.rmtree(tmp, ignore_errors=True)
    return root


def experiments() -> list:
    """The shipped experiments ``load`` takes by name (their paths under experiments/, without
    ``.toml``): ``load("table2")`` is experiments/table2.toml."""
    names = [n[len("experiments/"):-len(".toml")] for n, _ in _native.bundled()
             if n.startswith("experiments/") and n.endswith(".toml")]
    return sorted(names)


@_translated
def load(path: Union[str, "os.PathLike[str]"]) -> Experiment:
    """Loads an experiment file (with or without [sweep]), or a shipped one by name
    (``load("table2")``, see ``experiments()``); SafezonesError if it is invalid,
    FileNotFoundError (SafezonesFileNotFoundError) if it does not exist."""
    text = os.fspath(path)
    if not Path(text).exists() and not text.endswith(".toml") and text in experiments():
        text = str(_shipped_root() / "experiments" / f"{text}.toml")
    return Experiment(_native.load(text))


def _progress(progress: Union[bool, Callable[[int, int], Any], None]) -> Optional[Callable[[int, int], Any]]:
    """The callback ``run`` reports to: a tqdm bar on sys.stderr when tqdm is installed, else a
    line through sys.stderr every 10 %; a callable is called itself; False or None: nothing."""
    if progress is None or progress is False:
        return None
    if callable(progress):
        return progress
    try:
        from tqdm.auto import tqdm  # type: ignore[import-untyped,unused-ignore]
    except ImportError:
        tqdm = None
    state: dict = {}

    def report(done: int, total: int) -> None:
        if tqdm is not None:
            bar = state.get("bar")
            if bar is None:
                bar = state["bar"] = tqdm(total=total, unit="run", file=sys.stderr)
            bar.update(done - bar.n)
            if done >= total:
                bar.close()
            return
        step = max(total // 10, 1)
        if done == total or done // step != state.get("shown", 0) // step:
            state["shown"] = done
            print(f"progress: {done}/{total} runs", file=sys.stderr, flush=True)

    return report


@_translated
def run(experiment: Experiment, simulations: Optional[int] = None, threads: Optional[int] = None,
        out=None, force: bool = False, resume: bool = False,
        progress: Union[bool, Callable[[int, int], Any], None] = True) -> pd.DataFrame:
    """Runs every (simulation, approach) of the experiment: one row each, runs.csv's columns.

    ``simulations`` overrides the file's count for this call; ``threads`` defaults to all
    cores. Without ``out`` nothing is written; with it the results folder is written as
    ``safezones run`` writes it (``force`` to overwrite one, ``resume`` to complete one an
    interrupted batch left). A sweep's rows start with its point and swept values.

    ``progress``: True (a tqdm bar when tqdm is installed, else lines, on sys.stderr), False,
    or a callable ``progress(done, total)``. Ctrl-C raises ``Interrupted`` with the finished
    rows on its ``runs``.
    """
    try:
        columns = _native.run(experiment._native, simulations, threads,
                              None if out is None else str(out), force, resume, _progress(progress))
    except _native.Interrupted as e:
        raise Interrupted(e.args[0], _frame(e.args[1])) from None
    return _frame(columns)


@_translated
def read_runs(path) -> pd.DataFrame:
    """A runs.csv (a committed one, or a folder holding one) with the columns and dtypes ``run``
    gives: ``approach`` is text (``runs.approach == "1"`` matches on both)."""
    p = Path(path)
    if p.is_dir():
        p = p / "runs.csv"
    return _frame(_native.read_runs(str(p)))


def _columns(runs: pd.DataFrame) -> dict:
    return {c: runs[c].tolist() for c in runs.columns}


def _per_point(runs: pd.DataFrame, table: Callable) -> pd.DataFrame:
    if "point" not in runs.columns:
        return _frame(table(_columns(runs)))
    parts = []
    for point, rows in runs.groupby("point", sort=True):
        part = _frame(table(_columns(rows)))
        part.insert(0, "point", point)
        parts.append(part)
    return pd.concat(parts, ignore_index=True)


@_translated
def summary(runs: pd.DataFrame) -> pd.DataFrame:
    """summary.csv's table of ``runs`` (from ``run`` or pd.read_csv of a runs.csv): per
    approach and metric the runs, those timed out, diverged or faulted, and n, mean, std, min,
    max over the ok runs (per point of a sweep)."""
    return _per_point(runs, _native.summary)


@_translated
def paired(runs: pd.DataFrame) -> pd.DataFrame:
    """paired.csv's table of ``runs``: every pair of approaches task by task, per metric the
    mean difference with its 95 % bootstrap interval, the Wilcoxon p, the share where the
    first is better and the share equal (per point of a sweep)."""
    return _per_point(runs, _native.paired)


@_translated
def trace(experiment: Experiment, sim: int, approach: str, point: Optional[int] = None) -> pd.DataFrame:
    """One run's time series, one row per plant step (trace.csv's columns)."""
    return _frame(_native.trace(experiment._native, sim, approach, point))


def register(name: str, factory: Callable) -> None:
    """Registers a Python strategy: ``factory(**params)`` (e.g. its class) builds it from an
    approach's [approach.params]; experiments loaded afterwards may name it."""
    _native.register(name, factory)


def strategies() -> list:
    """The strategy names an experiment may use: the built-in ones, then the registered."""
    return _native.strategies().split(", ")
