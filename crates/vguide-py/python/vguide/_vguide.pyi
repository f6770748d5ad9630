"""Type stubs of the compiled module (the Rust side of ``vguide``)."""

from os import PathLike
from typing import Optional, Union

_Path = Union[str, PathLike[str]]
_Table = list[tuple[str, list[float]]]

__version__: str

def columns() -> list[tuple[str, str, str]]: ...
def simulate_file(path: _Path, unchecked: bool = False) -> _Table: ...
def simulate_toml(text: str, base_dir: _Path, unchecked: bool = False) -> _Table: ...
def read_log(path: _Path) -> _Table: ...
def log_trials(path: _Path) -> list[tuple[int, float, float, float, float, float, float, int]]: ...
def load_guide(
    path: _Path,
) -> tuple[float, float, list[float], list[list[float]], list[float], list[tuple[float, float]]]: ...
def import_demo(
    path: _Path, out: _Path, units: str = "m", options: list[tuple[str, float]] = ...
) -> str: ...
def experiment(
    name: str,
    out: _Path,
    subjects: int = 8,
    trials: int = 10,
    seed: int = 1,
    conditions: Optional[str] = None,
    sets: list[str] = ...,
    threads: int = 0,
    force: bool = False,
) -> tuple[list[str], list[tuple[int, str, int, str, float, float, float, float, float, int, float, float]]]: ...
def sweep_shard(
    experiment: str,
    vary: list[str],
    shard: str,
    out: _Path,
    subjects: int = 8,
    trials: int = 10,
    seed: int = 1,
    sets: list[str] = ...,
    threads: int = 1,
) -> str: ...
def sweep_merge(shards: list[_Path], out: _Path) -> str: ...
