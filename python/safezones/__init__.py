"""safezones from Python: experiments, runs as pandas DataFrames, stopping strategies in Python.

    import safezones
    exp = safezones.load("experiments/table2.toml")
    runs = safezones.run(exp, simulations=10)          # one row per (simulation, approach)
    safezones.summary(runs); safezones.paired(runs)     # summary.csv's and paired.csv's tables
    safezones.trace(exp, sim=5, approach="1")            # one run's time series

A strategy is any object with ``decide(ctx)`` returning ``ctx.decision(...)``; register a
factory for it by name (``safezones.register("mine", Mine)``) and add it beside the file's
approaches (``exp.add_approach("m", "mine", {"param": 1.0})``) or name it in an experiment file
loaded afterwards. It runs on exactly the tasks of the other approaches. Its decisions take
the GIL one at a time; the built-in approaches run on every thread meanwhile.
"""

from __future__ import annotations

import functools
from typing import Any, Callable, Optional, Sequence

import numpy as np
import pandas as pd

from . import _native
from ._native import Context, Decision, Stop

__all__ = [
    "Context",
    "Decision",
    "Experiment",
    "SafezonesError",
    "Stop",
    "load",
    "paired",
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


def _translated(f: Callable) -> Callable:
    @functools.wraps(f)
    def call(*args, **kwargs):
        try:
            return f(*args, **kwargs)
        except _native.Error as e:
            raise SafezonesError(*e.args) from None

    return call


def _frame(columns) -> pd.DataFrame:
    return pd.DataFrame({name: values for name, values in columns})


class Experiment:
    """An experiment file, loaded and validated (``load``): one experiment or a sweep."""

    def __init__(self, native: _native.Experiment):
        self._native = native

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
    @_translated
    def simulations(self, n: int) -> None:
        self._native.simulations = n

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
        self._native.add_approach(name, strategy, params or {})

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


@_translated
def load(path) -> Experiment:
    """Loads an experiment file (with or without [sweep]); SafezonesError if it is invalid."""
    return Experiment(_native.load(str(path)))


@_translated
def run(experiment: Experiment, simulations: Optional[int] = None, threads: Optional[int] = None,
        out=None, force: bool = False) -> pd.DataFrame:
    """Runs every (simulation, approach) of the experiment: one row each, runs.csv's columns.

    ``simulations`` overrides the file's count for this call; ``threads`` defaults to all
    cores. Without ``out`` nothing is written; with it the results folder is written as
    ``safezones run`` writes it (``force`` to overwrite one). A sweep's rows start with its
    point and swept values.
    """
    return _frame(_native.run(experiment._native, simulations, threads,
                              None if out is None else str(out), force))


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
