"""Executors for :func:`vguide.sweep` that ``concurrent.futures`` does not provide.

A process pool, or a Dask ``distributed.Client``, is passed to ``sweep(executor=...)`` as
it is. Ray has no ``concurrent.futures`` executor of its own, so :class:`RayExecutor`
gives it one: each ``submit`` becomes a Ray task, and its ``ObjectRef``'s ``future()`` is
the ``concurrent.futures.Future`` returned.

    import ray, vguide
    from vguide.executors import RayExecutor
    ray.init()                      # or ray.init(address="auto") on a cluster
    df = vguide.sweep("circle", ["k_sv=0:40:5"], out="out/s", executor=RayExecutor())
"""

from __future__ import annotations

from concurrent.futures import Future
from typing import Any, Callable, Dict, Optional


class RayExecutor:
    """``submit(fn, *args, **kwargs)`` as a Ray task on the cluster ``ray.init`` joined.

    ``num_cpus`` is what each task reserves (default 1: one shard per core)."""

    def __init__(self, num_cpus: float = 1.0) -> None:
        import ray  # imported here so that vguide itself never needs Ray

        if not ray.is_initialized():
            raise RuntimeError("RayExecutor: call ray.init(...) first")
        self._ray = ray
        self._num_cpus = num_cpus
        self._remote: Dict[Callable[..., Any], Any] = {}

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        remote = self._remote.get(fn)
        if remote is None:
            remote = self._ray.remote(num_cpus=self._num_cpus)(fn)
            self._remote[fn] = remote
        return remote.remote(*args, **kwargs).future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Nothing to release: the Ray cluster outlives the executor."""

    def __enter__(self) -> "RayExecutor":
        return self

    def __exit__(self, *exc: Optional[BaseException]) -> None:
        self.shutdown()
