"""Pictures people can read: the simulator's image with a title, a legend and a live window.

``Simulator.render`` draws the map (robots in their own colours, each with its path since reset
and the goal of its last goal-directed action). :func:`annotate` adds a title bar (scenario,
seed, step, explored %) and a legend of every colour in the image, one entry per robot;
:class:`HumanWindow` shows frames in a pygame window (``render_mode="human"``).
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from frontier_gym._core import Simulator, render_palette

_PALETTE = render_palette()
#: The colours of the map by name, as the legend lists them.
LEGEND: dict[str, tuple[int, int, int]] = dict(_PALETTE["legend"])
#: Robot ``i`` is drawn in ``ROBOT_COLOURS[i % len(ROBOT_COLOURS)]``.
ROBOT_COLOURS: list[tuple[int, int, int]] = list(_PALETTE["robots"])

_BAR = (236, 236, 240)
_TEXT = (20, 20, 20)


def robot_colour(i: int) -> tuple[int, int, int]:
    """The colour robot ``i`` is drawn in."""
    return ROBOT_COLOURS[i % len(ROBOT_COLOURS)]


def title_of(sim: Simulator, info: Mapping[str, Any] | None = None) -> str:
    """``office | seed 3 | step 120 | explored 45.2 %`` for the current state of ``sim``."""
    info = sim.info() if info is None else info
    seed = sim.episode_seed
    parts = [sim.name, f"seed {seed}" if seed is not None else "not reset"]
    parts.append(f"step {int(info['step'])}")
    parts.append(f"explored {100.0 * float(info['explored_fraction']):.1f} %")
    return " | ".join(parts)


def legend_entries(
    robots: int, show_truth: bool = False, show_scan: bool = True, safe_region: bool = False
) -> list[tuple[str, tuple[int, int, int]]]:
    """The legend of an image: the map colours it can contain, then one entry per robot."""
    entries = [
        (name, colour)
        for name, colour in LEGEND.items()
        if (show_truth or name != "unseen wall (truth)")
        and (show_scan or name != "lidar return")
        and (safe_region or name != "safe region")
    ]
    entries += [(f"robot {i}", robot_colour(i)) for i in range(robots)]
    return entries


def annotate(
    image: np.ndarray,
    title: str,
    entries: Sequence[tuple[str, tuple[int, int, int]]],
    note: str = "robots: disc, path since reset (light), goal (cross)",
) -> np.ndarray:
    """``image`` (uint8 ``(h, w, 3)``) with a title bar above and the legend below."""
    from PIL import Image, ImageDraw, ImageFont

    w = image.shape[1]
    font = ImageFont.load_default()
    pad, swatch, line = 6, 10, 16
    # Lay the legend out in rows that fit the width.
    rows: list[list[tuple[str, tuple[int, int, int]]]] = [[]]
    x = pad
    measure = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    for name, colour in entries:
        width = swatch + 4 + int(measure.textlength(name, font=font)) + 12
        if rows[-1] and x + width > w - pad:
            rows.append([])
            x = pad
        rows[-1].append((name, colour))
        x += width
    title_h = line + 2 * pad
    legend_h = pad + line * (len(rows) + 1) + pad
    canvas = Image.new("RGB", (w, title_h + image.shape[0] + legend_h), _BAR)
    canvas.paste(Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8)), (0, title_h))
    draw = ImageDraw.Draw(canvas)
    draw.text((pad, pad), title, fill=_TEXT, font=font)
    y = title_h + image.shape[0] + pad
    for row in rows:
        x = pad
        for name, colour in row:
            draw.rectangle([x, y + 2, x + swatch, y + 2 + swatch], fill=tuple(colour), outline=_TEXT)
            draw.text((x + swatch + 4, y), name, fill=_TEXT, font=font)
            x += swatch + 4 + int(draw.textlength(name, font=font)) + 12
        y += line
    draw.text((pad, y), note, fill=_TEXT, font=font)
    return np.asarray(canvas, dtype=np.uint8)


def annotated_frame(
    sim: Simulator,
    *,
    show_truth: bool = False,
    show_scan: bool = True,
    max_side: int = 800,
    info: Mapping[str, Any] | None = None,
) -> np.ndarray:
    """``sim.render(...)`` with its title and legend (see :func:`annotate`)."""
    image = sim.render(show_truth=show_truth, show_scan=show_scan, max_side=max_side)
    safe = sim.frontier_model == "safe_region"
    return annotate(image, title_of(sim, info), legend_entries(sim.num_robots, show_truth, show_scan, safe))


def display_problem() -> str | None:
    """Why no window can open here, or None: pygame missing, or no display on Linux."""
    try:
        import pygame  # noqa: F401
    except ImportError:
        return "render_mode='human' needs pygame: pip install 'frontier-gym[human]'"
    headless_driver = os.environ.get("SDL_VIDEODRIVER") in ("dummy", "offscreen")
    has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if sys.platform.startswith("linux") and not (has_display or headless_driver):
        return (
            "render_mode='human' needs a display: neither DISPLAY nor WAYLAND_DISPLAY is set "
            "(use render_mode='rgb_array', or SDL_VIDEODRIVER=dummy for a window nobody sees)"
        )
    return None


class HumanWindow:
    """A pygame window that shows frames at ``fps`` frames per second at most.

    Nothing is opened, or imported, until the first frame: an env in ``render_mode="human"``
    can be built, reset and checked (Gymnasium's ``check_env``, PettingZoo's ``render_test``)
    on a machine without a display. There, or without pygame, the first frame warns once
    (``UserWarning``, saying why) and frames are not shown."""

    def __init__(self, caption: str, fps: float) -> None:
        self._caption = caption
        self._fps = fps
        self._pygame: Any = None
        self._screen: Any = None
        self._clock: Any = None
        self._warned = False

    def show(self, frame: np.ndarray) -> None:
        """Draw ``frame`` (uint8 ``(h, w, 3)``); the window follows the frame's size."""
        if self._pygame is None:
            problem = display_problem()
            if problem is not None:
                if not self._warned:
                    warnings.warn(f"{problem}; frames are not shown", UserWarning, stacklevel=4)
                    self._warned = True
                return
            import pygame

            self._pygame = pygame
            self._clock = pygame.time.Clock()
        pg = self._pygame
        h, w = frame.shape[:2]
        if self._screen is None or self._screen.get_size() != (w, h):
            pg.display.init()
            self._screen = pg.display.set_mode((w, h))
            pg.display.set_caption(self._caption)
        pg.event.pump()  # keeps the window responsive
        surface = pg.surfarray.make_surface(np.ascontiguousarray(frame.transpose(1, 0, 2)))
        self._screen.blit(surface, (0, 0))
        pg.display.flip()
        self._clock.tick(self._fps)

    def close(self) -> None:
        if self._screen is not None:
            self._pygame.display.quit()
            self._screen = None


def window_for(render_mode: str | None, sim: Simulator, fps: float) -> HumanWindow | None:
    """The window of ``render_mode="human"`` (opened at its first frame), or None for the other
    modes."""
    return HumanWindow(f"frontier-gym: {sim.name}", fps) if render_mode == "human" else None


def render_env(
    render_mode: str | None, sim: Simulator, window: HumanWindow | None, show_truth: bool = False
) -> np.ndarray | None:
    """What an env's ``render()`` returns: the annotated frame for ``rgb_array``; for ``human``
    the frame goes to ``window`` and nothing is returned; None without a render mode."""
    if render_mode is None:
        return None
    frame = annotated_frame(sim, show_truth=show_truth)
    if window is not None:
        window.show(frame)
        return None
    return frame
