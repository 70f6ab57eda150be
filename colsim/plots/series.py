"""Time-series plots: one line per column, coloured by the swept parameter.

The kinds ``mass-center``, ``energy``, ``floor-force`` and ``overlap`` are one figure function
with different panels.  Long series are reduced to a min/max envelope per pixel-sized bin, so
peaks (floor-force spikes) survive and a million-sample series draws quickly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..diagnostics import OVERLAP_FLAG_LIMIT
from ..errors import SceneError
from ..io.results_file import ResultsFile
from .registry import PlotKind, register_plot_kind

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["Panel", "series_kind", "envelope", "POINTS_MAX"]

POINTS_MAX = 4000
"""Most points drawn per line; longer series are reduced to a min/max envelope."""


@dataclass(frozen=True)
class Panel:
    """One axes of a series figure.

    Attributes:
        series: the series name in the results file.
        label: the quantity, for the y axis (its unit is appended).
        log: logarithmic y axis.
        limit: a horizontal reference line (value, label), or None.
    """

    series: str
    label: str
    log: bool = False
    limit: tuple[float, str] | None = None


def series_kind(name: str, description: str, panels: Sequence[Panel], *, optional: bool = False) -> PlotKind:
    """A plot kind drawing ``panels`` stacked over a shared time axis.

    With ``optional``, panels whose series the file lacks are left out (at least one must be
    there); otherwise every series is required.
    """

    def draw(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
        from .keys import add_key, column_key  # Matplotlib, only when drawing

        present = [p for p in panels if p.series in results.series_names]
        missing = [p.series for p in panels if p.series not in results.series_names]
        if not present or (missing and not optional):
            wanted = " or ".join(missing) if optional else ", ".join(missing)
            raise SceneError("--kind", name, f"needs the series {wanted}; {results.path} holds {', '.join(results.series_names) or 'no series'} "
                                             f"(add it to record.series, e.g. --set 'record.series=[\"{missing[0]}\"]')")
        key = column_key(results, columns)
        axes = figure.subplots(len(present), 1, sharex=True, squeeze=False)[:, 0]
        for ax, panel in zip(axes, present):
            data = results.series(panel.series, columns)
            for row, color, style, label in zip(data, key.colors, key.styles, key.labels or [None] * len(data)):
                t, y = envelope(results.time, row)
                ax.plot(t, y, color=color, linestyle=style, label=label, linewidth=1.0)
            if panel.log:
                ax.set_yscale("log")
            if panel.limit is not None:
                ax.axhline(panel.limit[0], color="crimson", linestyle="--", linewidth=1.0, label=panel.limit[1])
            unit = results.units.get(panel.series, "")
            ax.set_ylabel(f"{panel.label} [{unit}]" if unit else panel.label)
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("time t [s]")
        title = f"{results.scene_name}: {description}"
        if not results.complete:
            title += f" (incomplete: stopped at t = {results.stopped_at:.4g} s)"
        figure.suptitle(title + (f"\n{key.note}" if key.note else ""), fontsize="medium")
        add_key(figure, list(axes), key)
        if panels[0].limit is not None and key.labels is None:
            axes[0].legend(fontsize="small", frameon=False)

    return PlotKind(name, description, draw)


def envelope(time: np.ndarray, values: np.ndarray, *, points: int = POINTS_MAX) -> tuple[np.ndarray, np.ndarray]:
    """``(time, values)`` reduced to at most ``points`` points: the min and max of each bin."""
    if len(values) <= points:
        return time, values
    bins = points // 2
    edges = np.linspace(0, len(values), bins + 1).astype(int)
    t_out = np.repeat(time[edges[:-1]], 2)
    with np.errstate(invalid="ignore"):
        lo = np.fmin.reduceat(values, edges[:-1])
        hi = np.fmax.reduceat(values, edges[:-1])
    return t_out, np.column_stack([lo, hi]).reshape(-1)


for _kind in (
    series_kind("mass-center", "mass center of each column", [Panel("mass_center", "mass center ȳ")]),
    series_kind("energy", "energies of each column", [Panel("kinetic_energy", "kinetic energy", log=True),
                                                      Panel("potential_energy", "potential energy"),
                                                      Panel("elastic_energy", "elastic energy", log=True),
                                                      Panel("total_energy", "total energy")], optional=True),
    series_kind("floor-force", "force of the floor on the lowest sphere", [Panel("floor_force", "floor force F_fl")]),
    series_kind("overlap", "largest contact overlap so far", [Panel("max_overlap", "largest overlap δ_max",
                                                                    limit=(OVERLAP_FLAG_LIMIT, f"{OVERLAP_FLAG_LIMIT} d: flag limit (§6.3)"))]),
):
    register_plot_kind(_kind)
