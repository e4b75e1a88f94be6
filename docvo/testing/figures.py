"""Readability checks of a drawn matplotlib figure: every series can be seen, no text lies on other
text, legends sit outside the data, log axes read as plain numbers.  docvo's figure tests apply
them to every figure kind (``tests/viz/test_figure_readability.py``); ``problems(fig)`` checks a
figure of your own.

A series is *visible* when hiding it changes the rendered image, drawn without antialiasing (so a
line fully covered by another, or drawn outside the view, is not); text overlap is measured on matplotlib's own text
extents in the rendered figure.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.container import Container


def _render(fig) -> np.ndarray:
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba()).copy()


def series(ax) -> list[tuple[str, list]]:
    """``(label, artists)`` of every labelled series of ``ax``: error-bar and bar containers, and
    lines with a label outside any container."""
    out, in_container = [], set()
    for c in ax.containers:
        kids = [a for a in Container.get_children(c) if a is not None]
        in_container.update(id(a) for a in kids)
        if c.get_label() and not c.get_label().startswith("_"):
            out.append((c.get_label(), kids))
    for line in ax.lines:
        if id(line) not in in_container and line.get_label() and not line.get_label().startswith("_"):
            out.append((line.get_label(), [line]))
    return out


def _without_antialiasing(fig) -> None:
    """Lines and collections drawn aliased: two identical antialiased lines compound their edge
    coverage, so a line fully under its twin would still change a few hundred edge pixels."""
    for ax in fig.axes:
        for artist in [*ax.lines, *ax.collections, *ax.patches]:
            if hasattr(artist, "set_antialiased"):
                artist.set_antialiased(False)


def hidden_series(fig) -> list[str]:
    """Labels of the series whose removal leaves the rendered figure unchanged (drawn without
    antialiasing, so that "unchanged" is exact)."""
    _without_antialiasing(fig)
    base = _render(fig)
    hidden = []
    for ax in fig.axes:
        for label, artists in series(ax):
            states = [a.get_visible() for a in artists]
            for a in artists:
                a.set_visible(False)
            if np.array_equal(_render(fig), base):
                hidden.append(f"{ax.get_title() or 'axes'}: {label}")
            for a, v in zip(artists, states):
                a.set_visible(v)
    return hidden


def drawn_tick_labels(axis) -> list:
    """The tick labels ``axis`` draws (those of ticks inside the view; ``get_ticklabels`` also
    returns the ones outside it)."""
    out = []
    for tick in axis._update_ticks():   # what Axis.draw draws
        out += [t for t in (tick.label1, tick.label2) if t.get_visible()]
    return out


def _texts(fig) -> list:
    out = [t for t in (fig._suptitle, getattr(fig, "_supxlabel", None), getattr(fig, "_supylabel", None)) if t is not None]
    for ax in fig.axes:
        out += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label]
        axes = [ax.xaxis, ax.yaxis] + ([ax.zaxis] if hasattr(ax, "zaxis") else [])
        if hasattr(ax, "zaxis"):
            out.append(ax.zaxis.label)
        for axis in axes:
            out += drawn_tick_labels(axis)
        legend = ax.get_legend()
        if legend is not None:
            out += legend.get_texts()
        out += [t for t in ax.texts]
    out += [t for legend in fig.legends for t in legend.get_texts()]
    return [t for t in out if t.get_visible() and t.get_text().strip()]


def overlapping_texts(fig, slack_px: float = 1.0) -> list[tuple[str, str]]:
    """Pairs of drawn texts whose extents overlap by more than ``slack_px`` in both directions."""
    _render(fig)
    renderer = fig.canvas.get_renderer()
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in _texts(fig)]
    pairs = []
    for i, (a, ba) in enumerate(boxes):
        for b, bb in boxes[i + 1 :]:
            w = min(ba.x1, bb.x1) - max(ba.x0, bb.x0)
            h = min(ba.y1, bb.y1) - max(ba.y0, bb.y0)
            if w > slack_px and h > slack_px:
                pairs.append((a, b))
    return pairs


def legends_inside_axes(fig) -> list[str]:
    """Legends (of an axes or the figure) whose box overlaps the data area of some axes."""
    _render(fig)
    renderer = fig.canvas.get_renderer()
    legends = [lg for ax in fig.axes if (lg := ax.get_legend()) is not None] + list(fig.legends)
    bad = []
    for lg in legends:
        box = lg.get_window_extent(renderer)
        for ax in fig.axes:
            if hasattr(ax, "zaxis"):
                continue   # a 3-D panel's box is mostly empty margin
            a = ax.get_window_extent(renderer)
            if min(box.x1, a.x1) - max(box.x0, a.x0) > 1 and min(box.y1, a.y1) - max(box.y0, a.y0) > 1:
                bad.append(", ".join(t.get_text() for t in lg.get_texts()))
    return bad


def scientific_log_ticks(fig) -> list[str]:
    """Tick labels of log axes written in scientific notation (``4x10^0``, ``10^{-1}``)."""
    _render(fig)
    bad = []
    for ax in fig.axes:
        for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
            if scale == "log":
                bad += [t.get_text() for t in drawn_tick_labels(axis) if "\\times" in t.get_text() or "^" in t.get_text()]
    return bad


def problems(fig) -> dict[str, list]:
    """Everything wrong with ``fig`` by the checks above (empty lists: nothing)."""
    return {"hidden series": hidden_series(fig), "overlapping texts": overlapping_texts(fig),
            "legends over data": legends_inside_axes(fig), "scientific log ticks": scientific_log_ticks(fig)}
