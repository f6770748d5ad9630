"""vguide: haptic guidance of velocity, from Python.

The Rust crates do the work; this module hands their tables to numpy and pandas.

    import vguide
    df = vguide.simulate("examples/passive.toml")          # one row per servo tick
    results = vguide.experiment("trajectory", out="out/t") # results.csv as a DataFrame
    log = vguide.read_log("out/session.mcap")              # every tick of a session
    sweep = vguide.sweep("circle", ["k_sv=0:40:5"], out="out/s", executor=pool)

Every function raises ``ValueError`` with the library's message (it names the file, key
or value at fault and the valid range) on bad input.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import Executor
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np
import pandas as pd

from . import _vguide

__all__ = [
    "columns",
    "simulate",
    "read_log",
    "log_trials",
    "load_guide",
    "import_demo",
    "experiment",
    "sweep",
    "__version__",
]

__version__: str = _vguide.__version__

PathLike = Union[str, "os.PathLike[str]"]


def _frame(table: Sequence[tuple[str, list[float]]]) -> pd.DataFrame:
    return pd.DataFrame({name: np.asarray(values, dtype=np.float64) for name, values in table})


def columns() -> pd.DataFrame:
    """The per-tick columns of ``simulate``, ``read_log`` and the CLI's CSVs: name, unit, description."""
    return pd.DataFrame(_vguide.columns(), columns=["name", "unit", "description"])


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ValueError(f"scenario value {v!r}: expected a number, bool, string or list")


def _toml(tables: Mapping[str, Mapping[str, Any]]) -> str:
    lines = []
    for table, keys in tables.items():
        if not isinstance(keys, Mapping):
            raise ValueError(f"scenario table [{table}]: expected a dict of keys")
        lines.append(f"[{table}]")
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in keys.items())
    return "\n".join(lines) + "\n"


def simulate(
    config: Union[PathLike, Mapping[str, Mapping[str, Any]]],
    *,
    base_dir: Optional[PathLike] = None,
    unchecked: bool = False,
) -> pd.DataFrame:
    """Simulate a scenario: a TOML file (as ``vguide simulate --config``) or a dict of
    tables ({"fixture": {"kind": "passive"}, ...}; relative files resolve against
    ``base_dir``, default the working directory). One row per tick, the CSV's columns."""
    if isinstance(config, Mapping):
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        return _frame(_vguide.simulate_toml(_toml(config), str(base), unchecked))
    return _frame(_vguide.simulate_file(os.fspath(config), unchecked))


def read_log(path: PathLike) -> pd.DataFrame:
    """Every tick of a session log (MCAP from ``vguide run`` or ``serve``), the CSV's columns."""
    return _frame(_vguide.read_log(os.fspath(path)))


def log_trials(path: PathLike) -> pd.DataFrame:
    """Speed matching of a log per marked trial (trial -1: the whole session): the
    paper's Err (eq. 23, m²/s), the distance covered and the speed error against v_d."""
    rows = _vguide.log_trials(os.fspath(path))
    return pd.DataFrame(
        rows,
        columns=["trial", "t_start", "t_end", "err", "covered_m", "speed_err_mean", "speed_err_rms", "ticks"],
    )


def load_guide(path: PathLike) -> dict[str, Any]:
    """A guide from ``vguide demo import``: length_m, duration_s, and numpy arrays s (m),
    points (n × 3, m), speed (m/s), pauses (rows of s, dwell_s)."""
    length, duration, s, points, speed, pauses = _vguide.load_guide(os.fspath(path))
    return {
        "length_m": length,
        "duration_s": duration,
        "s": np.asarray(s),
        "points": np.asarray(points).reshape(-1, 3),
        "speed": np.asarray(speed),
        "pauses": np.asarray(pauses).reshape(-1, 2),
    }


def import_demo(
    path: PathLike,
    out: PathLike,
    *,
    units: str = "m",
    position_window: Optional[float] = None,
    speed_window: Optional[float] = None,
    filter_order: Optional[int] = None,
    pause_speed: Optional[float] = None,
    pause_min: Optional[float] = None,
    resample_step: Optional[float] = None,
) -> dict[str, Any]:
    """Import a demonstration CSV (a header naming t, x, y, z; metres, or ``units="mm"``)
    into a guide file at ``out``, as ``vguide demo import`` does (smoothing windows in s,
    pause threshold in m/s, resampling step in m; None keeps the default), and return it as
    :func:`load_guide` does."""
    given = {
        "position_window": position_window,
        "speed_window": speed_window,
        "filter_order": filter_order,
        "pause_speed": pause_speed,
        "pause_min": pause_min,
        "resample_step": resample_step,
    }
    options = [(k, float(v)) for k, v in given.items() if v is not None]
    written = _vguide.import_demo(os.fspath(path), os.fspath(out), units, options)
    return load_guide(written)


def _results_frame(header: Sequence[str], rows: Iterable[tuple]) -> pd.DataFrame:
    return pd.DataFrame(list(rows), columns=list(header))


def experiment(
    name: str,
    *,
    out: PathLike,
    subjects: int = 8,
    trials: int = 10,
    seed: int = 1,
    conditions: Optional[Sequence[str]] = None,
    set: Optional[Mapping[str, float]] = None,
    threads: int = 0,
    force: bool = False,
) -> pd.DataFrame:
    """Run one of the paper's tests (speed-matching, circle, trajectory) with simulated
    subjects, as ``vguide experiment`` does (results.csv, summary.md, retention.csv into
    ``out``; no figures), and return results.csv as a DataFrame."""
    sets = [f"{k}={v}" for k, v in (set or {}).items()]
    header, rows = _vguide.experiment(
        name,
        os.fspath(out),
        subjects,
        trials,
        seed,
        ",".join(conditions) if conditions else None,
        sets,
        threads,
        force,
    )
    return _results_frame(header, rows)


def sweep(
    experiment: str,
    vary: Sequence[str],
    *,
    out: PathLike,
    subjects: int = 8,
    trials: int = 10,
    seed: int = 1,
    set: Optional[Mapping[str, float]] = None,
    shards: Optional[int] = None,
    executor: Optional[Executor] = None,
) -> pd.DataFrame:
    """Run an experiment over a grid (``vary``: "key=start:stop:count" or "key=v1,v2,..."),
    as ``vguide sweep`` does, and return the merged sweep.csv as a DataFrame.

    The grid is cut into ``shards`` slices (default: 1 without an executor, else 4), each
    run by ``executor.submit`` (any ``concurrent.futures``-style executor: a process pool,
    Dask ``distributed``'s ``Client``, or Ray through :class:`vguide.executors.RayExecutor`), into ``out/shard-i``, then joined
    into ``out/sweep.csv``: byte-identical to the unsharded run's."""
    out = Path(out)
    n = shards if shards is not None else (4 if executor is not None else 1)
    sets = [f"{k}={v}" for k, v in (set or {}).items()]
    dirs = [str(out / f"shard-{i}") for i in range(1, n + 1)]
    jobs = [
        (experiment, list(vary), f"{i}/{n}", d, subjects, trials, seed, sets, 1)
        for i, d in enumerate(dirs, start=1)
    ]
    if executor is None:
        for job in jobs:
            _sweep_shard(*job)
    else:
        for future in [executor.submit(_sweep_shard, *job) for job in jobs]:
            future.result()
    merged = _vguide.sweep_merge(dirs, str(out))
    return _read_csv(merged)


def _sweep_shard(*job: Any) -> str:
    """One shard (a plain Python function, so that every engine can ship it: Ray's
    ``remote`` takes functions, not the compiled module's builtins)."""
    return _vguide.sweep_shard(*job)


def _read_csv(path: PathLike) -> pd.DataFrame:
    """A CSV of Rust's shortest round-trip numbers, read back to the same doubles."""
    if int(pd.__version__.split(".")[0]) >= 3:
        return pd.read_csv(path)
    return pd.read_csv(path, float_precision="round_trip")
