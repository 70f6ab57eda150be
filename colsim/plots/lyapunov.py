"""Plot kind ``lyapunov``: the largest Lyapunov exponent λ against the swept parameter.

One set of points with their 95% intervals per group of columns sharing the other swept values,
the line λ = 0, and — where the file holds Poincaré samples — the regime boundaries of the
{t₁} map (red dashed, :mod:`colsim.analysis.regimes`) and where λ turns positive (green dotted,
:mod:`colsim.analysis.chaos_onset`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.chaos_onset import lyapunov_onset
from ..analysis.recorded import Recorded
from ..analysis.regimes import regime_boundaries
from ..io.results_file import ResultsFile
from .longtime_kinds import AXIS_LABELS, swept_axis
from .registry import PlotKind, register_plot_kind

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_lyapunov", "draw_lyapunov"]

PREFERRED = ("floor.amplitude", "floor.frequency", "floor.relaxation", "column.particles", "contact.restitution")


def plot_lyapunov(ax: "Axes", x: np.ndarray, lam: np.ndarray, error: np.ndarray, *, xlabel: str, label: str = "",
                  boundaries: Sequence[float] = (), onset: float = np.nan) -> None:
    """λ ± its 95% half-width against ``x``, λ = 0, Poincaré boundaries and the onset of λ > 0."""
    order = np.argsort(x)
    ax.errorbar(x[order], lam[order], yerr=np.nan_to_num(error[order]), fmt="o-", ms=3, lw=0.8, capsize=2, label=label or None)
    ax.axhline(0.0, color="grey", lw=0.8)
    for value in boundaries:
        if np.isfinite(value):
            ax.axvline(value, ls="--", color="tab:red", lw=0.8)
    if np.isfinite(onset):
        ax.axvline(onset, ls=":", color="tab:green", lw=1.2)
    ax.set(xlabel=xlabel, ylabel="largest Lyapunov exponent λ [1/s]")
    if label:
        ax.legend(fontsize=7)


def draw_lyapunov(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    rec = Recorded.from_file(results, columns)
    path = swept_axis(rec, PREFERRED)
    x = rec.values(path).astype(float)
    lam, error = rec.summary["lyapunov"], rec.summary.get("lyapunov_error", np.full(rec.column_count, np.nan))
    ax = figure.subplots()
    descending = path == "floor.relaxation"
    for group, mask in rec.groups((path,)):
        boundaries: Sequence[float] = ()
        if "poincare_mass_center" in rec.poincare and mask.sum() > 2:
            boundaries = regime_boundaries(x[mask], rec.poincare["poincare_mass_center"][mask][:, :, 0], descending=descending).midpoints()
        lo, hi = lyapunov_onset(x[mask], lam[mask], error[mask], descending=descending)
        onset = hi if not np.isfinite(lo) else 0.5 * (lo + hi)
        plot_lyapunov(ax, x[mask], lam[mask], error[mask], xlabel=AXIS_LABELS.get(path, path), label=group, boundaries=boundaries, onset=onset)
    figure.suptitle(f"{results.scene_name}: largest Lyapunov exponent (95% intervals; red dashed: Poincaré regime boundaries, "
                    "green dotted: λ > 0 from)", fontsize="medium")


register_plot_kind(PlotKind("lyapunov", "largest Lyapunov exponent λ ± its 95% interval vs the swept parameter, with the Poincaré regime "
                            "boundaries where recorded (record.summary = [\"lyapunov\"])", draw_lyapunov, ("lyapunov",)))
