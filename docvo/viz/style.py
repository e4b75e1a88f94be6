"""One look for every figure: a fixed colour per method family, distinct line styles and markers
for the variants of a family drawn together, and plain tick labels.

A series' *family* is read off its label, so that the same method has the same colour in every
figure, whatever the row is called there:

* ``ground truth``: black;
* the uncorrected start (``initial poses (none)``, ``Pose-CNN alone``, ``do nothing``): grey;
* DOC+ (labels starting ``DOC+``): red;  DOC and Adam (``DOC...``, ``Adam...``): blue;
* Gauss-Newton (``Gauss-Newton...``, ``GN``): green;  Levenberg-Marquardt (``Levenberg-Marquardt...``,
  ``LM``): purple;
* anything else (a plug-in method, a study's own rows): the remaining colours in order of
  appearance.

Within one figure each series gets its own line style and marker (by position), the later variants
of a family a darker or lighter shade, and the widths fall from the first series to the last, so
that a series drawn exactly over another never hides it (its edges, dashes' gaps and markers show).
"""

from __future__ import annotations

import re
from typing import Any, Iterable, Mapping

#: Family -> colour (matplotlib's tab10 where it has one).
FAMILY_COLOURS: dict[str, str] = {
    "ground truth": "#000000",
    "start": "#7f7f7f",
    "doc": "#1f77b4",
    "doc+": "#d62728",
    "gauss-newton": "#2ca02c",
    "levenberg-marquardt": "#9467bd",
}
#: Colours for the other series, in order of appearance in a figure.
OTHER_COLOURS: tuple[str, ...] = ("#ff7f0e", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#393b79", "#637939", "#843c39")
LINE_STYLES: tuple[Any, ...] = ("-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 1)))
MARKERS: tuple[str, ...] = ("o", "s", "^", "D", "v", "P", "X", "*")

_START = ("initial poses", "none", "pose-cnn alone", "do nothing", "noisy init")


#: A leading item tag, as the paper's Table III names its rows: ``(a) DOC w/o mask``.
_ITEM_TAG = re.compile(r"^\([a-z0-9]{1,3}\)\s*")


def family(label: str) -> str | None:
    """The method family of a series label (module docstring), None for any other series; a
    leading item tag (``(h) DOC+``) is skipped."""
    s = _ITEM_TAG.sub("", label.strip().lower())
    if s == "ground truth":
        return "ground truth"
    if s.startswith(_START):
        return "start"
    if s.startswith("doc+"):
        return "doc+"
    if s.startswith(("doc", "adam")):
        return "doc"
    if s.startswith(("gauss-newton", "gn")):
        return "gauss-newton"
    if s.startswith(("levenberg-marquardt", "lm")):
        return "levenberg-marquardt"
    return None


def family_colour(fam: str, variant: int = 0) -> str:
    """The colour of the ``variant``-th series of family ``fam`` in one figure: the family's own
    colour for the first (0), darker or lighter shades of it for the later ones."""
    return _shade(FAMILY_COLOURS[fam], variant)


def _colours(labels: Iterable[str], families: Mapping[str, str] | None, shade: bool) -> dict[str, str]:
    """``label -> colour`` in order: a family's colour (its later variants shaded if ``shade``), the
    family from ``families`` or else from the label; other series the remaining colours in order."""
    out: dict[str, str] = {}
    used_in_family: dict[str, int] = {}
    others = 0
    for label in dict.fromkeys(labels):
        fam = (families or {}).get(label) or family(label)
        if fam in FAMILY_COLOURS:
            k = used_in_family.get(fam, 0)
            used_in_family[fam] = k + 1
            out[label] = family_colour(fam, k if shade else 0)
        else:
            out[label] = OTHER_COLOURS[others % len(OTHER_COLOURS)]
            others += 1
    return out


def series_styles(labels: Iterable[str], base_width: float = 1.0, step: float = 0.6, widest: float = 3.4) -> dict[str, dict[str, Any]]:
    """``label -> {"color", "ls", "marker", "lw"}`` for the series of one figure, in drawing order:
    the colour from the family (shaded for its later variants), the line style and marker from the
    position, and widths that fall by ``step`` points from the first series to the last (from at most
    ``widest``), so that a series drawn exactly over an earlier one leaves the earlier one's edges in
    sight."""
    names = list(dict.fromkeys(labels))
    colours = _colours(names, None, shade=True)
    return {label: {"color": colours[label], "ls": LINE_STYLES[j % len(LINE_STYLES)], "marker": MARKERS[j % len(MARKERS)],
                    "lw": min(base_width + step * (len(names) - 1 - j), widest)}
            for j, label in enumerate(names)}


def row_colours(labels: Iterable[str], families: Mapping[str, str] | None = None) -> dict[str, str]:
    """``label -> colour`` for rows that never overlap (one per line of a forest plot): each row its
    family's own colour, unshaded, the family from ``families`` (label -> family, for rows whose
    label does not name their method, such as ``(f) d_m = 2 m``) or else from the label; other rows
    the remaining colours in order."""
    return _colours(labels, families, shade=False)


#: The k-th variant of a family: its colour mixed with black (> 0) or white (< 0) by this much.
_SHADES = (0.0, 0.4, -0.45, 0.65, -0.7)


def _shade(colour: str, k: int) -> str:
    """``colour`` darkened or lightened for the ``k``-th variant (the first keeps the family's colour)."""
    from matplotlib.colors import to_hex, to_rgb

    f = _SHADES[k % len(_SHADES)]
    rgb = to_rgb(colour)
    target = 0.0 if f > 0 else 1.0
    return to_hex(tuple(c + abs(f) * (target - c) for c in rgb))


def plain_ticks(axis: Any) -> None:
    """Major and minor tick labels of ``axis`` as plain numbers (``4``, ``0.02``), not ``4x10^0``;
    minor ticks are labelled only where a log axis spans at most a decade (else they crowd)."""
    from matplotlib.ticker import FuncFormatter

    def minor(v: float, _: Any) -> str:
        lo, hi = sorted(axis.get_view_interval())
        return f"{v:g}" if lo > 0 and hi / lo <= 10 else ""

    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(FuncFormatter(minor))


def legend_outside(ax: Any, **kwargs: Any) -> Any:
    """A legend to the right of ``ax``, outside its data."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=kwargs.pop("fontsize", 7), **kwargs)
