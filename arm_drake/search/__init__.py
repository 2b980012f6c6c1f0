"""Search layer: the report's alpha search, straightforward (:mod:`.reference`) and batched (:mod:`.batched`)."""

from __future__ import annotations

import inspect
import sys
import types
from pathlib import Path

from ..boundary import guarded, instance
from ..errors import ConfigError
from ..model.linearize import LinearModel
from .grid import SearchConfig, SearchResult

#: Above this many combinations a search runs only when asked to (``allow_large``).
MAX_COMBINATIONS = 1_000_000
#: Bytes per combination of the CSV table (measured on the report grid, rounded up).
CSV_BYTES_PER_ROW = 200


def check_size(spec: SearchConfig, allow_large: bool = False) -> int:
    """The number of combinations, or a ConfigError above :data:`MAX_COMBINATIONS` unless allowed."""

    n = 1
    for size in (spec or SearchConfig()).grid_sizes():  # counted, not made: a refused grid costs nothing
        n *= size
    if n > MAX_COMBINATIONS and not allow_large:
        raise ConfigError(
            f"search: {n} combinations (a CSV of about {n * CSV_BYTES_PER_ROW / 1e9:.1f} GB) is above the "
            f"{MAX_COMBINATIONS} run without asking; expected coarser search steps, or --allow-large"
        )
    return n


def search(model, spec: SearchConfig | None = None, csv_path: str | Path | None = None, progress: bool = False,
           *, fast: bool = True, workers: int | None = None, executor=None, allow_large: bool = False) -> SearchResult:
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
    allow_large : bool
        Run grids above :data:`MAX_COMBINATIONS` (refused otherwise, before any work).
    """
    instance(model, LinearModel, "search(model)", "a LinearModel (from arm_drake.linear_model)")
    check_size(spec, allow_large)
    if fast:
        # lazy: each path imports scipy's placement and its block machinery
        from .batched import run_fast_search

        return run_fast_search(model, spec, csv_path, progress, workers=workers, executor=executor)
    # lazy: each path imports scipy's placement and its block machinery
    from .reference import run_search

    return run_search(model, spec, csv_path, progress)


class _CallableSearchPackage(types.ModuleType):
    """``arm_drake.search`` names both this package and the API's :func:`search`: once any module of the
    package is imported, Python's import system sets the package itself as the attribute ``search`` of
    ``arm_drake``, so ``ad.search`` may be either. The package calls the function (through the API's boundary,
    as ``ad.search`` does), so ``ad.search(model, ...)`` is the search whichever the name holds."""

    def __call__(self, *args, **kwargs):
        return guarded(search, "search")(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableSearchPackage
sys.modules[__name__].__signature__ = inspect.signature(search)  # what help() and the boundary's checks see
