"""Progress of a long experiment: tqdm on stderr, counting its units (designs, runs, cells).

Shown only on a terminal (tqdm's ``disable=None``): a pipe, a log file and the tests see nothing, and
``--json`` turns it off, so stdout stays the JSON alone.
"""

from __future__ import annotations


class _Quiet:
    """A bar that shows nothing."""

    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def progress_bar(total: int, desc: str, unit: str, enabled: bool = True):
    """A tqdm bar of ``total`` ``unit``s on stderr (on a terminal only), or one that shows nothing."""
    if not enabled:
        return _Quiet()
    import sys

    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=f" {unit}", disable=None, leave=False, file=sys.stderr,
                dynamic_ncols=True)


__all__ = ["progress_bar"]
