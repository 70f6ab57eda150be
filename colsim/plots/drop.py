"""Drop-test figures from a ``colsim drop`` results file (dissertation §3.3, Figs. 3.6–3.9).

- ``drop-force``: F_fl(t) for N = 1 … 16, one small panel each (Fig. 3.6);
- ``drop-force-all``: F_fl(t) of every column on one axes, coloured by N (Fig. 3.8);
- ``drop-duration``: Δτ_F against N with the fit, the theory and the dissertation's line (Fig. 3.7);
- ``drop-restitution``: e_eff (3.5) against N (Fig. 3.9);
- ``drop-contacts``: the peak force of every contact along the chain and its time, for a few N.

Each value of g gets its own line style (solid for the first, dashed for the next, …).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.drop import DISSERTATION_DROP, DropReport, drop_report
from ..errors import SceneError
from ..io.results_file import ResultsFile
from ..scene.shorttime import DROP_SERIES, DROP_SUMMARIES
from .registry import PlotKind, register_plot_kind
from .results_model import results_model

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["draw_force_panels", "draw_force_all", "draw_duration", "draw_restitution", "draw_contacts", "SMALL_MULTIPLES"]

MS = 1e3
"""Times are drawn in ms."""
SMALL_MULTIPLES = 16
"""Panels of ``drop-force``: the smallest columns, as Fig. 3.6 shows N = 1 … 16."""
STYLES = ("-", "--", ":", "-.")


def _load(results: ResultsFile) -> DropReport:
    return drop_report(results_model(results), results.summary, time_end=results.stopped_at)


def _styles(report: DropReport) -> dict[float, str]:
    return {g.gravity: STYLES[i % len(STYLES)] for i, g in enumerate(report.groups)}


def draw_force_panels(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    """Fig. 3.6: one panel per N for the smallest N among ``columns``."""
    report = _load(results)
    styles = _styles(report)
    sizes = sorted({report.columns[c].particles for c in columns})[:SMALL_MULTIPLES]
    rows = int(np.ceil(len(sizes) / 4))
    axes = figure.subplots(rows, min(4, len(sizes)), sharex=True, sharey=True, squeeze=False).reshape(-1)
    shown = [c for c in columns if report.columns[c].particles in sizes]
    force = results.series("floor_force", shown)
    end = max(report.columns[c].contact_duration for c in shown)
    for ax, n in zip(axes, sizes):
        for row, c in enumerate(shown):
            col = report.columns[c]
            if col.particles == n:
                ax.plot(results.time * MS, force[row], color="black", linestyle=styles[col.gravity], linewidth=0.8, label=f"g = {col.gravity:g}")
        ax.set_title(f"N = {n}", fontsize="x-small", pad=2)
        ax.set_xlim(0.0, 1.1 * end * MS)
        ax.tick_params(labelsize="x-small")
        ax.grid(True, alpha=0.3)
    for ax in axes[len(sizes):]:
        ax.set_visible(False)
    axes[0].legend(fontsize="xx-small", frameon=False)
    figure.supxlabel("time t [ms]", fontsize="small")
    figure.supylabel("floor force F_fl [N]", fontsize="small")
    figure.suptitle(f"{results.scene_name}: floor force of columns of N spheres (cf. Fig. 3.6)", fontsize="small")


def draw_force_all(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    """Fig. 3.8: every column's F_fl(t), coloured by N."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    report = _load(results)
    styles = _styles(report)
    ax = figure.subplots()
    sizes = [report.columns[c].particles for c in columns]
    norm = Normalize(vmin=min(sizes), vmax=max(sizes))
    cmap = colormaps["viridis"]
    force = results.series("floor_force", columns)
    for row, c in enumerate(columns):
        col = report.columns[c]
        ax.plot(results.time * MS, force[row], color=cmap(norm(col.particles)), linestyle=styles[col.gravity], linewidth=0.7)
    end = max(report.columns[c].contact_duration for c in columns)
    ax.set_xlim(0.0, 1.05 * end * MS)
    ax.set_xlabel("time t [ms]")
    ax.set_ylabel("floor force F_fl [N]")
    ax.grid(True, alpha=0.3)
    figure.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="N")
    note = ", ".join(f"g = {g:g}: {'solid' if s == '-' else 'dashed' if s == '--' else 'dotted' if s == ':' else 'dash-dot'}" for g, s in styles.items())
    figure.suptitle(f"{results.scene_name}: floor force of every column (cf. Fig. 3.8); {note}", fontsize="small")


def draw_duration(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    """Fig. 3.7: Δτ_F against N, fits, theory and the dissertation's fit, log y axis."""
    report = _load(results)
    styles = _styles(report)
    ax = figure.subplots()
    chosen = set(columns)
    n_all = np.array(sorted({report.columns[c].particles for c in columns}), dtype=float)
    for g in report.groups:
        members = [c for c in g.columns if c in chosen]
        if not members:
            continue
        n = np.array([report.columns[c].particles for c in members], dtype=float)
        tau = np.array([report.columns[c].contact_duration for c in members])
        points = ax.plot(n, tau * MS, marker="o", markersize=3, linestyle="none", label=f"colsim, g = {g.gravity:g}")[0]
        if g.duration_fit is not None:
            fit = g.duration_fit
            ax.plot(n_all, fit(n_all) * MS, color=points.get_color(), linestyle=styles[g.gravity], linewidth=0.8,
                    label=f"fit ({fit.slope * MS:.4g} N + {fit.intercept * MS:.3g}) ms")
    theory = report.groups[0].duration_slope_theory
    if theory is not None:
        ax.plot(n_all, theory * n_all * MS, color="0.3", linestyle="-.", linewidth=0.8, label=f"theory N(1 + e)√(m/K₁) = {theory * MS:.4g} N ms")
    ref = DISSERTATION_DROP
    ax.plot(n_all, (ref["duration_slope"] * n_all + ref["duration_intercept"]) * MS, color="tab:red", linewidth=1.0,
            label=f"dissertation ({ref['duration_slope'] * MS:g} N + {ref['duration_intercept'] * MS:g}) ms")
    ax.set_yscale("log")
    ax.set_xlabel("N")
    ax.set_ylabel("contact duration Δτ_F [ms]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small", frameon=False)
    figure.suptitle(f"{results.scene_name}: contact duration of the column with the floor (cf. Fig. 3.7)", fontsize="small")


def draw_restitution(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    """Fig. 3.9: e_eff (3.5) against N."""
    report = _load(results)
    ax = figure.subplots()
    chosen = set(columns)
    for g in report.groups:
        members = [c for c in g.columns if c in chosen]
        n = [report.columns[c].particles for c in members]
        ax.plot(n, [report.columns[c].restitution_effective for c in members], marker="o", markersize=3, linewidth=0.8,
                linestyle=_styles(report)[g.gravity], label=f"g = {g.gravity:g}")
    single = next((g.single for g in report.groups if g.single), None)
    if single is not None:
        ax.axhline(single["restitution_theory"], color="0.4", linestyle="--", linewidth=0.8, label=f"law's e = {single['restitution_theory']:g}")
    ax.set_xlabel("N")
    ax.set_ylabel("e_eff = √(Σv′²)/(√N v_imp)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", frameon=False)
    figure.suptitle(f"{results.scene_name}: effective restitution of the column (3.5; cf. Fig. 3.9)", fontsize="small")


CONTACT_SIZES = 6
"""Column sizes ``drop-contacts`` draws at most (spread over the N present)."""


def draw_contacts(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    """The peak force of every contact along the chain and its time, for a few column sizes: the
    compression front climbs the column (the times), overshooting the floor's peak on the way."""
    from matplotlib import colormaps

    report = _load(results)
    styles = _styles(report)
    sizes = sorted({report.columns[c].particles for c in columns if report.columns[c].particles >= 2})
    if not sizes:
        raise SceneError("--columns", ", ".join(map(str, columns)), "columns with N ≥ 2 (a single sphere has no contact but the floor)")
    picks = sorted({sizes[round(i)] for i in np.linspace(0, len(sizes) - 1, min(CONTACT_SIZES, len(sizes)))})
    cmap = colormaps["viridis"]
    colors = {n: cmap(0.85 * j / max(len(picks) - 1, 1)) for j, n in enumerate(picks)}
    ax_f, ax_t = figure.subplots(1, 2, sharex=True)
    for c in columns:
        col = report.columns[c]
        if col.particles not in colors:
            continue
        i = np.arange(col.particles)
        style = dict(color=colors[col.particles], linestyle=styles[col.gravity], linewidth=0.9, marker="o", markersize=1.8)
        ax_f.plot(i, results.summary["contact_force_peak"][c, :col.particles], label=f"N = {col.particles}, g = {col.gravity:g}", **style)
        ax_t.plot(i, results.summary["contact_force_peak_time"][c, :col.particles] * MS, **style)
    single = next((g.single for g in report.groups if g.single), None)
    if single is not None:
        ax_f.axhline(single["force_max_theory"], color="0.4", linestyle="--", linewidth=0.8, label="one sphere on the floor, closed form")
    ax_f.set_ylabel("peak contact force [N]")
    ax_t.set_ylabel("time of the peak [ms]")
    for ax in (ax_f, ax_t):
        ax.set_xlabel("contact i (0: the floor; i: spheres i and i + 1)", fontsize="small")
        ax.grid(True, alpha=0.3)
    ax_f.legend(fontsize="xx-small", frameon=False, ncol=2, loc="lower left")
    figure.suptitle(f"{results.scene_name}: peak force of every contact along the chain and when it came", fontsize="small")


_NEEDS = DROP_SUMMARIES + DROP_SERIES
for _kind in (
    PlotKind("drop-force", "floor force of the columns N = 1 … 16, one panel each (Fig. 3.6)", draw_force_panels, _NEEDS, "colsim drop"),
    PlotKind("drop-force-all", "floor force of every column, coloured by N (Fig. 3.8)", draw_force_all, _NEEDS, "colsim drop"),
    PlotKind("drop-duration", "contact duration Δτ_F against N with fits (Fig. 3.7)", draw_duration, _NEEDS, "colsim drop"),
    PlotKind("drop-restitution", "effective restitution e_eff against N (Fig. 3.9)", draw_restitution, _NEEDS, "colsim drop"),
    PlotKind("drop-contacts", "peak force of every contact along the chain and its time, a few N", draw_contacts, _NEEDS, "colsim drop"),
):
    register_plot_kind(_kind)
