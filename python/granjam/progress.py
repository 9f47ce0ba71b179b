"""Progress bars for long calls (tqdm), and the rule for when they are shown."""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager

__all__ = ["Chunks", "progress_bar", "show_progress"]


def show_progress(progress: bool | None) -> bool:
    """Whether to draw a bar: as asked, or by default when stderr is a terminal."""
    if progress is None:
        return sys.stderr.isatty()
    if not isinstance(progress, bool):
        raise TypeError(f"progress must be True, False or None, got {type(progress).__name__}")
    return progress


@contextmanager
def progress_bar(total: int, unit: str, desc: str, enabled: bool, initial: int = 0):
    """A tqdm bar over ``total`` units (rate and time left included), ``initial`` of them
    done already (a resumed study: shown at once, not at the first update after 0.1 s),
    or a stand-in that does nothing when ``enabled`` is false."""
    if not enabled:
        yield _NoBar()
        return
    from tqdm.auto import tqdm

    with tqdm(total=total, initial=initial, unit=unit, desc=desc, dynamic_ncols=True, leave=True) as bar:
        yield bar


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str) -> None:
        pass


class Chunks:
    """Sizes of successive chunks of work that each take about ``target`` seconds.

    The first chunk is one unit; each next one is scaled by how long the last took, so
    a call with a bar makes only a few more crossings into the core than one without,
    and the bar still moves at least every few seconds.
    """

    def __init__(self, total: int, target: float = 1.0) -> None:
        self.left = total
        self.size = 1
        self.target = target
        self._started = 0.0

    def next(self) -> int:
        self._started = time.perf_counter()
        return min(self.size, self.left)

    def done(self, n: int) -> None:
        self.left -= n
        elapsed = time.perf_counter() - self._started
        per_unit = elapsed / max(n, 1)
        wanted = int(self.target / per_unit) if per_unit > 0 else self.size * 4
        self.size = max(1, min(self.size * 4, wanted))
