"""How long work reports itself: console tables, progress bars only where someone watches (a terminal), and
notices (a plot not written, a curve with nothing to draw) through the ``frontier_gym`` logger,
which users silence or redirect as any other (``logging.getLogger("frontier_gym")``)."""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from typing import Any

from tqdm import tqdm

LOGGER = logging.getLogger("frontier_gym")


def notice(message: str) -> None:
    """Tell the user something they may want to act on; the work goes on."""
    LOGGER.warning(message)


#: The skipped dataset maps already reported by this process.
_SKIPPED_TOLD: set[str] = set()


def report_skipped_maps(skipped: Sequence[tuple[str | os.PathLike[str], str]]) -> None:
    """One warning line per map of ``skipped`` (``Simulator.skipped_maps()``: path and error,
    ``world.skip_bad_maps``), once per process however many environments meet it."""
    for path, error in skipped:
        if str(path) not in _SKIPPED_TOLD:
            _SKIPPED_TOLD.add(str(path))
            # Map-file errors name the file already.
            notice(f"skipped a map that does not load: {error}" if str(path) in error else f"skipped map {path}: {error}")


def progress_bar(total: int | None, *, unit: str, desc: str, enabled: bool = True, **kwargs: Any) -> tqdm:
    """A tqdm bar when ``enabled`` and stderr is a terminal (none when it is a log file or a
    pipe: a redrawn bar there is thousands of lines)."""
    return tqdm(total=total, unit=unit, desc=desc, disable=None if enabled else True, **kwargs)


def pyplot(figure: str) -> Any:
    """``matplotlib.pyplot`` on the Agg backend, or None with a notice that ``figure`` is not
    written (matplotlib is the ``plot`` extra; what the figure shows is written anyway)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        notice(f"{figure} not written: the plot needs matplotlib (pip install 'frontier-gym[plot]')")
        return None
    return plt


def aligned(header: list[str], rows: list[list[str]]) -> list[str]:
    """``header`` and ``rows`` as lines of right-aligned columns (the first left-aligned), each
    column as wide as its widest cell, columns two spaces apart however wide the values."""
    widths = [max(len(line[k]) for line in [header, *rows]) for k in range(len(header))]
    return [
        f"{line[0]:<{widths[0]}}" + "".join(f"  {c:>{w}}" for c, w in zip(line[1:], widths[1:], strict=True))
        for line in [header, *rows]
    ]
