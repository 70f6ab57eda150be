"""Wave figures from a ``colsim wave`` results file (dissertation §3.2).

- ``wave-speed``: v_k^{k+1} along the chain (Fig. 3.4), main front and 10⁻⁶ N threshold, one panel
  per law variant, with the law's theory;
- ``wave-strength``: column speed against the leading pulse's peak particle velocity v_m and the
  peak contact force F_m at mid-chain on log–log axes, every law, with the fitted exponents and
  the law's theory in its velocity and its force form;
- ``wave-force``: force against time (cf. Fig. 3.3): the floor force and the resultant force on
  each sphere the run recorded (``sphere_force_<k>``, by default spheres 1, N/2 and N), with each
  sphere's leading-pulse peak, for the strongest pulse of each law variant.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.wave import WaveReport, mid_chain, middle_half, pairwise_speeds, theory_speed, theory_speed_force, wave_report
from ..diagnostics import series_base
from ..errors import SceneError
from ..io.results_file import ResultsFile
from ..engine.model import Model
from ..scene.shorttime import WAVE_SUMMARIES
from .registry import PlotKind, register_plot_kind
from .results_model import results_model

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["draw_speed_along_chain", "draw_speed_vs_strength", "draw_force_vs_time", "recorded_spheres"]

MS = 1e3
"""Times are drawn in ms."""


def _load(results: ResultsFile) -> tuple[Model, WaveReport]:
    model = results_model(results)
    return model, wave_report(model, results.summary)


def _by_variant(report: WaveReport, columns: Sequence[int]) -> dict[str, list[int]]:
    groups: dict[str, list[int]] = {}
    for c in columns:
        groups.setdefault(report.columns[c].variant, []).append(c)
    return groups


def _strength_colors(report: WaveReport, columns: Sequence[int]) -> dict[int, object]:
    from matplotlib import colormaps

    strengths = sorted({report.columns[c].strength for c in columns})
    cmap = colormaps["viridis"]
    return {c: cmap(0.85 * strengths.index(report.columns[c].strength) / max(len(strengths) - 1, 1)) for c in columns}


def draw_speed_along_chain(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    """Fig. 3.4: v_k^{k+1} against k, per law variant."""
    model, report = _load(results)
    groups = _by_variant(report, columns)
    colors = _strength_colors(report, columns)
    axes = figure.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (variant, members) in zip(axes, groups.items()):
        top = 0.0
        for c in members:
            col = report.columns[c]
            n = col.particles
            k = np.arange(1, n)
            front = pairwise_speeds(results.summary["front_time"][c, :n], col.diameter)
            threshold = pairwise_speeds(results.summary["arrival_time"][c, :n], col.diameter)
            ax.plot(k, front, color=colors[c], linewidth=1.2, label=f"a/d = {col.strength:g}")
            ax.plot(k, threshold, color=colors[c], linewidth=0.8, linestyle=":")
            ax.plot([1, n - 1], [col.theory] * 2, color=colors[c], linewidth=0.8, linestyle="--")
            measured = front[np.isfinite(front)]
            top = max(top, float(measured.max()) if measured.size else 0.0, col.theory if np.isfinite(col.theory) else 0.0)
        first, last = middle_half(report.columns[members[0]].particles)
        ax.axvspan(first + 0.5, last + 0.5, color="0.9", zorder=0)
        ax.set_ylim(0.0, 1.5 * top)
        ax.set_title(variant, fontsize="small")
        ax.set_ylabel("v_k^(k+1) [m/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", frameon=False, ncol=2)
    axes[-1].set_xlabel("k: speed between spheres k and k + 1 (3.1)")
    figure.suptitle(f"{results.scene_name}: speed along the chain — solid: main front, dotted: {report.threshold:g} N threshold, "
                    "dashed: theory; grey: middle half (column speed)", fontsize="small")


def draw_speed_vs_strength(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    """Column speed against the leading pulse's peak particle velocity v_m and the peak contact
    force F_m at mid-chain, log–log, with the fits and the law's theory in each form; below, the
    speed over each form of the theory."""
    from matplotlib.ticker import NullFormatter

    model, report = _load(results)
    groups = _by_variant(report, columns)
    (ax_v, ax_f), (ratio_v, ratio_f) = figure.subplots(2, 2, sharex="col", sharey="row", gridspec_kw={"height_ratios": (2, 1)})
    markers = "os^vD<>"
    for i, (variant, members) in enumerate(groups.items()):
        cols = [report.columns[c] for c in members]
        group = next(g for g in report.groups if g.variant == variant)
        speed = np.array([c.speed.slope for c in cols])
        speed_error = np.array([c.speed.slope_error for c in cols])
        panels = ((ax_v, ratio_v, "pulse_velocity", "pulse_velocity_range", "ratio", group.exponent_velocity, group.theory_velocity, theory_speed),
                  (ax_f, ratio_f, "contact_force", "contact_force_range", "ratio_force", group.exponent_contact, group.theory_force, theory_speed_force))
        for ax, below, name, span, ratio_name, fit, theory, theory_at in panels:
            amplitude = np.array([getattr(c, name) for c in cols])
            lo, hi = np.array([getattr(c, span) for c in cols]).T
            marker = markers[i % len(markers)]
            line = ax.errorbar(amplitude, speed, yerr=speed_error, xerr=[amplitude - lo, hi - amplitude], linestyle="none", marker=marker,
                               markersize=4, elinewidth=0.7, capsize=1.5, label=variant)[0]
            color = line.get_color()
            span_fit = _positive_span(amplitude)
            if fit is not None and span_fit is not None:
                grid = np.geomspace(*span_fit, 50)
                theory_text = "" if theory is None else f", theory {theory:.4g}"
                ax.plot(grid, np.exp(fit(np.log(grid))), color=color, linewidth=0.8, label=f"fit p = {fit.slope:.4g} ± {fit.slope_error:.2g}{theory_text}")
            span_theory = _positive_span(np.concatenate([lo, hi]))
            if span_theory is not None:
                grid = np.geomspace(*span_theory, 50)
                ax.plot(grid, theory_at(model, members[0], grid), color=color, linestyle="--", linewidth=0.8, alpha=0.8)
            ratio = np.array([getattr(c, ratio_name) for c in cols])
            below.errorbar(amplitude, ratio, yerr=ratio * speed_error / speed, linestyle="-", linewidth=0.6, marker=marker, markersize=4,
                           elinewidth=0.7, capsize=1.5, color=color)
    mid = mid_chain(report.columns[columns[0]].particles) + 1
    for ax in (ax_v, ax_f):
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="xx-small", frameon=False)
    for ax, label in ((ratio_v, f"leading pulse's peak velocity v_m, sphere {mid} [m/s]"), (ratio_f, f"peak contact force F_m, spheres {mid}–{mid + 1} [N]")):
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.axhline(1.0, color="0.3", linewidth=0.8)
        ax.set_xlabel(label, fontsize="small")
        ax.grid(True, which="both", alpha=0.3)
    ax_v.set_ylabel("column speed [m/s]")
    ratio_v.set_ylabel("speed / theory")
    ratio_v.set_title("velocity form V(v_m)", fontsize="x-small", pad=2)
    ratio_f.set_title("force form V(F_m)", fontsize="x-small", pad=2)
    figure.suptitle(f"{results.scene_name}: wave speed against the leading pulse's amplitude at mid-chain (dashed: the law's theory)\n"
                    "bars: the speed's 95% interval and the amplitude's range over the middle half, where the speed is measured", fontsize="small")


def _positive_span(values: np.ndarray) -> tuple[float, float] | None:
    """(smallest, largest) of the finite positive ``values`` for a log axis: None when fewer than
    two distinct ones (a pulse that did not reach mid-chain leaves NaN or 0)."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0 or values.min() == values.max():
        return None
    return float(values.min()), float(values.max())


def recorded_spheres(results: ResultsFile, quantity: str = "sphere_force") -> list[int]:
    """The spheres (1-based) whose ``quantity`` series (``sphere_force_<k>`` ...) the file holds."""
    return sorted(int(name.rpartition("_")[2]) for name in results.series_names if series_base(name) == quantity and name != quantity)


def draw_force_vs_time(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    """Cf. Fig. 3.3: the floor force and the resultant force on each recorded sphere
    (``record.spheres``, ``colsim wave --spheres``) against time, with each sphere's leading-pulse
    peak, for the strongest pulse of each law variant."""
    from matplotlib import colormaps

    model, report = _load(results)
    spheres = recorded_spheres(results)
    if not spheres:
        raise SceneError("--kind", "wave-force", f"needs the series sphere_force_<k>, which {results.path} lacks; "
                         "colsim wave records them (--spheres)")
    groups = _by_variant(report, columns)
    chosen = [max(members, key=lambda c: report.columns[c].strength) for members in groups.values()]
    axes = figure.subplots(len(chosen), 1, squeeze=False)[:, 0]
    floor = results.series("floor_force", chosen)
    forces = {k: results.series(f"sphere_force_{k}", chosen) for k in spheres}
    cmap = colormaps["plasma"]
    colors = {k: cmap(0.8 * j / max(len(spheres) - 1, 1)) for j, k in enumerate(spheres)}
    t = results.time * MS
    for i, (ax, c) in enumerate(zip(axes, chosen)):
        col = report.columns[c]
        ax.plot(t, floor[i], color="0.6", linewidth=0.8, label="floor force F_fl")
        for k in spheres:
            ax.plot(t, forces[k][i], color=colors[k], linewidth=1.0, label=f"sphere {k}")
            ax.plot([results.summary["pulse_force_peak_time"][c, k - 1] * MS], [results.summary["pulse_force_peak"][c, k - 1]], marker="o",
                    markersize=3.5, color=colors[k], linestyle="none")
        end = results.summary["front_time"][c, col.particles - 1]
        ax.set_xlim(0.0, min(float(t[-1]), 2.0 * end * MS) if np.isfinite(end) else float(t[-1]))
        ax.set_title(f"{col.variant}, a/d = {col.strength:g}", fontsize="small")
        ax.set_ylabel("force [N]")
        ax.set_xlabel("time t [ms]")  # every panel: their time ranges differ (each ends after its own front's arrival)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="xx-small", loc="upper right", framealpha=0.85)
    figure.suptitle(f"{results.scene_name}: resultant contact force on chosen spheres (upward positive) against time; "
                    "dots: the leading pulse's peak", fontsize="small")


for _kind in (
    PlotKind("wave-speed", "wave speed v_k^(k+1) along the chain (Fig. 3.4)", draw_speed_along_chain, WAVE_SUMMARIES, "colsim wave"),
    PlotKind("wave-strength", "wave speed against pulse strength, log–log, every law", draw_speed_vs_strength, WAVE_SUMMARIES, "colsim wave"),
    PlotKind("wave-force", "floor force and resultant forces on chosen spheres against time (cf. Fig. 3.3)", draw_force_vs_time,
             WAVE_SUMMARIES + ("floor_force", "sphere_force"), "colsim wave"),
):
    register_plot_kind(_kind)
