"""Colours keyed to the swept parameter: a legend for a few columns, a colour bar for many.

Every figure that draws one line per column uses :func:`column_key` and :func:`add_key`, so a
column has the same colour in every kind of plot.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from ..io.results_file import ResultsFile

__all__ = ["ColumnKey", "column_key", "add_key", "LEGEND_COLUMNS_MAX", "PHYSICAL_NAMES", "quantity_name", "quantity_label"]

LEGEND_COLUMNS_MAX = 10
"""Up to this many columns a legend names each; above, a colour bar shows the swept value."""
COLORMAP = "viridis"
LINE_STYLES = ("-", "--", ":", "-.")
LINE_STYLE_NAMES = {"-": "solid", "--": "dashed", ":": "dotted", "-.": "dash-dot"}
PHYSICAL_NAMES = {
    "floor.amplitude": "tap amplitude a/d", "floor.frequency": "tap frequency f", "floor.relaxation": "rest after a tap t_r",
    "floor.taps": "number of taps", "floor.start": "first tap at", "column.particles": "spheres N", "column.diameter": "diameter d",
    "column.density": "density ρ", "column.mass": "sphere mass m", "gravity.g": "gravity g", "contact.law": "contact law",
    "contact.k1": "loading stiffness K₁", "contact.restitution": "restitution e", "contact.reload": "reload rule",
    "contact.youngs_modulus": "Young's modulus E", "contact.poisson_ratio": "Poisson ratio ν", "initial.state": "initial state",
    "initial.velocity": "initial velocity", "initial.height": "release height h", "run.substeps": "steps per half-period n",
    "run.dt": "time step dt", "run.precision": "precision", "dt": "time step dt",
}
"""Physical names of the dotted paths a sweep most often varies (docs/physics.md); other paths
show their own name."""


def quantity_name(path: str) -> str:
    """The physical name of a dotted path: ``floor.amplitude`` → ``tap amplitude a/d``."""
    return PHYSICAL_NAMES.get(path, path)


def quantity_label(path: str, unit: str) -> str:
    """An axis or colour-bar label: the physical name with its unit (``rest after a tap t_r [s]``);
    a ratio already in diameters (a/d) or a pure number shows none."""
    name = quantity_name(path)
    if unit in ("", "-") or (unit == "d" and name.endswith("/d")):
        return name
    return f"{name} [{unit}]"


@dataclass(frozen=True)
class ColumnKey:
    """How the lines of the selected columns are told apart.

    Attributes:
        colors: one colour per selected column.
        styles: one line style per selected column (a second, categorical parameter).
        labels: one legend label per selected column (None: no legend; ``"_nolegend_"`` skips one).
        colorbar: (mappable, label) of a colour bar, or None.
        note: what the colours and line styles do not show, for the title ("" if nothing).
    """

    colors: list[Any]
    styles: list[str]
    labels: list[str] | None
    colorbar: tuple[ScalarMappable, str] | None
    note: str = ""


def column_key(results: ResultsFile, columns: Sequence[int]) -> ColumnKey:
    """Colours keyed to the first parameter that varies between ``columns`` (numeric first), line
    styles to a second one with at most four values (categorical first); a legend for a few
    columns, a colour bar for many.  ``note`` says which parameter each shows, by physical name
    and dotted path, and names any other varying parameter the lines do not tell apart."""
    index = np.asarray(columns, dtype=int)
    varying = {path: values[index] for path, values in results.columns.items()
               if path != "dt" and len(set(values[index].tolist())) > 1}
    numeric = [path for path, values in varying.items() if values.dtype.kind in "fiu"]
    categorical = [path for path in varying if path not in numeric]
    color_path = (numeric + categorical + [None])[0]
    few = [path for path in categorical + numeric if path != color_path and len(set(varying[path].tolist())) <= len(LINE_STYLES)]
    style_path = few[0] if few else None
    if color_path in numeric:
        norm = Normalize(vmin=float(varying[color_path].min()), vmax=float(varying[color_path].max()))
        cmap = colormaps[COLORMAP]
        colors = [cmap(norm(float(v))) for v in varying[color_path]]
    else:
        codes = _codes(varying[color_path]) if color_path else list(range(len(index)))
        colors = [colormaps["tab10"](code % 10) for code in codes]
    styles = [LINE_STYLES[code % len(LINE_STYLES)] for code in _codes(varying[style_path])] if style_path else ["-"] * len(index)
    notes = [f"colour: {quantity_name(color_path)} ({color_path})"] if color_path and (style_path or len(varying) > 1) else []
    if style_path:
        notes.append(f"line style: {quantity_name(style_path)} ({style_path}: " + ", ".join(
            f"{_value(v)} {LINE_STYLE_NAMES[LINE_STYLES[c % len(LINE_STYLES)]]}" for v, c in _categories(varying[style_path])) + ")")
    others = [p for p in varying if p not in (color_path, style_path)]
    notes += [f"also varying, not shown: {', '.join(f'{quantity_name(p)} ({p})' for p in others)}"] if others else []
    note = "; ".join(notes)
    if len(index) <= LEGEND_COLUMNS_MAX:
        labels = [_label(int(c), varying, i) for i, c in enumerate(index)] if len(index) > 1 else None
        return ColumnKey(colors, styles, labels, None, note)
    if color_path in numeric:
        unit = results.units.get(color_path, "")
        mappable = ScalarMappable(norm=norm, cmap=cmap)
        return ColumnKey(colors, styles, None, (mappable, f"{quantity_label(color_path, unit)}\n({color_path})"), note)
    if color_path is None:
        return ColumnKey(colors, styles, None, None, note)
    first: dict[Any, int] = {}
    for i, value in enumerate(varying[color_path].tolist()):
        first.setdefault(value, i)
    labels = [f"{quantity_name(color_path)} = {v}" if first[v] == i else "_nolegend_" for i, v in enumerate(varying[color_path].tolist())]
    return ColumnKey(colors, styles, labels, None, note)


def add_key(figure: Figure, axes: Sequence[Axes], key: ColumnKey) -> None:
    """Draw the legend (on the first axes) or the colour bar (beside all axes)."""
    if key.labels is not None:
        axes[0].legend(fontsize="small", frameon=False)
    if key.colorbar is not None:
        mappable, label = key.colorbar
        figure.colorbar(mappable, ax=list(axes), label=label)


def _label(column: int, varying: dict[str, np.ndarray], position: int) -> str:
    if not varying:
        return f"column {column}"
    return ", ".join(f"{quantity_name(path)} = {_value(values[position])}" for path, values in varying.items())


def _value(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, (float, np.floating)) else str(value)


def _codes(values: np.ndarray) -> list[int]:
    """The index of each value among the distinct values, in order of first appearance."""
    order = list(dict.fromkeys(values.tolist()))
    return [order.index(v) for v in values.tolist()]


def _categories(values: np.ndarray) -> list[tuple[Any, int]]:
    """The distinct values and their codes."""
    return [(v, i) for i, v in enumerate(dict.fromkeys(values.tolist()))]
