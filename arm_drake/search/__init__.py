"""Search layer: the report's alpha search, straightforward (:mod:`.reference`) and batched (:mod:`.batched`)."""

from __future__ import annotations

from pathlib import Path

from .grid import SearchConfig, SearchResult


def search(model, spec: SearchConfig | None = None, csv_path: str | Path | None = None, progress: bool = False,
           fast: bool = True, workers: int | None = None, executor=None) -> SearchResult:
    """The report's alpha search: the batched path by default, the plain loop with ``fast=False``.

    Both use the same placement (scipy's Tits-Yang) and the same metric
    definitions; tests and ``benchmarks/search.py`` show they agree.

    Parameters
    ----------
    model : LinearModel
    spec : Search, optional
    csv_path : path, optional
        The full table (written whole or not at all).
    progress : bool
    fast : bool
    workers : int, optional
        Processes of the default executor (batched path).
    executor : concurrent.futures.Executor, optional
        Runs the batched path's blocks instead (a Dask client's executor, say).
    """
    if fast:
        from .batched import run_fast_search

        return run_fast_search(model, spec, csv_path, progress, workers, executor=executor)
    from .reference import run_search

    return run_search(model, spec, csv_path, progress)
