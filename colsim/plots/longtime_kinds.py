"""Long-time plot kinds (dissertation ch. 4–6) from a swept run's results file.

Each kind draws a per-column quantity of :mod:`colsim.analysis.recorded` against the swept
parameter it is about (N, e, a/d, f or t_r: the first of its preferred ones the file sweeps),
one set of points per group of columns sharing the other swept values, with the dissertation's
fitted form where it has one (:mod:`colsim.analysis.sweep_fits`); the Poincaré kinds draw one
panel per group.  The drawing itself is :mod:`colsim.plots.longtime`'s, the report's own.

- ``stopping-time``: t_s by the energy, plateau and combined criteria (Figs. 4.9, 4.14–4.16, 4.19);
- ``collision-frequency``: binned f_c(t) and the mean f̄_c (Figs. 4.11–4.13, 4.18);
- ``dilation``: (ȳ/d)_max, y^d_max, 𝒦_max (Figs. 5.18–5.26);
- ``flight-time``: t_flight (Figs. 6.8–6.9);
- ``poincare``: incremental maps at chosen phases (Fig. 6.22); ``bifurcation``: the map at one
  phase with the regime boundaries (Figs. 6.5, 6.15–6.19, 6.24); ``dilation-map`` (Fig. 6.23);
- ``s-y``: S_ȳ with the regime boundaries (Figs. 6.11–6.14, 6.20);
- ``cooling`` and ``expansion``: series coloured by the swept parameter (Figs. 4.3–4.6, 4.10;
  5.20), beside the ``mass-center`` and ``energy`` kinds (Figs. 5.1, 5.12, 5.17, 5.22).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.recorded import Recorded, collision_means, flight_times, mass_center_spread, maxima
from ..analysis.sweep_fits import FIT_KINDS, map_parameter, regime_rows
from ..analysis.collisions import BIN_WIDTH, collision_counts
from ..analysis.regimes import regime_boundaries
from ..errors import SceneError
from ..io.results_file import ResultsFile
from .keys import quantity_name
from .registry import PlotKind, register_plot_kind
from .series import Panel, series_kind

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["AXIS_LABELS", "swept_axis", "chosen_phases"]

AXIS_LABELS = {"column.particles": "N", "contact.restitution": "e", "floor.amplitude": "a/d", "floor.frequency": "f [Hz]",
               "floor.relaxation": "t_r [s]"}
"""Axis labels of the swept parameters the dissertation plots against."""
INCREMENTAL_MAPS = 10
"""Panels of ``poincare`` when no phases are chosen: evenly spread over the recorded phases (Fig. 6.22)."""
PANEL_SIZE = (4.2, 3.3)
"""Size of one panel [inch]."""


def swept_axis(rec: Recorded, preferred: Sequence[str]) -> str:
    """The first of ``preferred`` that ``rec`` sweeps, else its first numeric swept path."""
    for path in (*preferred, *rec.swept):
        if path in rec.swept and rec.values(path).dtype.kind in "fiu":
            return path
    raise SceneError("--kind", "a swept run", f"a results file whose columns differ in a numeric parameter ({rec.origin} sweeps none)")


def _label(path: str) -> str:
    """The swept parameter's symbol as the dissertation plots it, else its physical name (docs/physics.md)."""
    return AXIS_LABELS.get(path, quantity_name(path))


def _panels(figure: "Figure", count: int, *, columns: int = 3) -> np.ndarray:
    across = min(count, columns)
    rows = -(-count // across)
    figure.set_size_inches(PANEL_SIZE[0] * across, PANEL_SIZE[1] * rows)
    axes = np.ravel(figure.subplots(rows, across, squeeze=False))
    for ax in axes[count:]:
        figure.delaxes(ax)
    return axes[:count]


def _title(figure: "Figure", results: ResultsFile, text: str) -> None:
    figure.suptitle(f"{results.scene_name}: {text}", fontsize="medium")


def _points(ax: "Axes", rec: Recorded, path: str, values: np.ndarray, usable: np.ndarray, *, ylabel: str, fit_kind: str = "") -> None:
    """``values`` against swept ``path``, one set per group, with the fit of ``fit_kind`` where
    the x is that fit's (its first form)."""
    from .longtime import plot_fit

    x = rec.values(path).astype(float)
    form = FIT_KINDS[fit_kind].forms[0] if fit_kind and path in FIT_KINDS[fit_kind].swept else None
    for group, mask in rec.groups((path,)):
        ok = mask & usable & np.isfinite(values)
        fit = None
        if form is not None:
            try:
                fit = form.fit(x[ok], values[ok])
            except (RuntimeError, ValueError):
                fit = None
        plot_fit(ax, x[ok], values[ok], fit, label=group or "all columns", xlabel=_label(path), ylabel=ylabel)


def draw_stopping(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    rec = Recorded.from_file(results, columns)
    path = swept_axis(rec, ("column.particles", "contact.restitution"))
    fit = {"column.particles": "stopping-vs-n", "contact.restitution": "stopping-vs-e"}.get(path, "stopping-vs-n")
    times = FIT_KINDS[fit].y(rec)  # t_s [s] by criterion, where it held (and e < 1 for (4.13))
    for ax, (label, (t_s, usable)) in zip(_panels(figure, len(times)), times.items()):
        _points(ax, rec, path, t_s, usable, ylabel=f"stopping time {label}", fit_kind=fit)
    _title(figure, results, "stopping time, where the criterion held over the last tenth of the run")


def draw_collisions(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    from .longtime import plot_collision_rate

    rec = Recorded.from_file(results, columns)
    path = swept_axis(rec, ("column.particles", "contact.restitution"))
    fit = {"column.particles": "collision-frequency-vs-n", "contact.restitution": "collision-frequency-vs-e"}.get(path, "")
    left, right = _panels(figure, 2, columns=2)
    starts, counts = collision_counts(rec.time, rec.series("collisions"))
    plot_collision_rate(left, starts, counts, rec.values(path).astype(float), bin_width=BIN_WIDTH, label=_label(path), xlabel="time t [s]")
    simpson = collision_means(rec)["Simpson"]
    _points(right, rec, path, simpson, np.isfinite(simpson), ylabel="mean collision frequency f̄_c (Simpson) [1/s]", fit_kind=fit)
    _title(figure, results, f"collision frequency in {BIN_WIDTH:g} s bins and its mean up to the plateau")


def draw_dilation(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    rec = Recorded.from_file(results, columns)
    path = swept_axis(rec, ("floor.amplitude", "floor.frequency", "column.particles", "contact.restitution"))
    values = maxima(rec)
    labels = {"mass_center_max": "(ȳ/d)_max [-]", "height_max": "y^d_max [d]", "scaled_energy_max": r"$\mathcal{K}_{max}$ [-]"}
    for ax, (name, y) in zip(_panels(figure, len(values)), values.items()):
        _points(ax, rec, path, y, np.isfinite(y), ylabel=labels[name], fit_kind="dilation-vs-amplitude")
    _title(figure, results, "largest expansion over the run, Table 5.1's maxima")


def draw_flight(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    rec = Recorded.from_file(results, columns)
    path = swept_axis(rec, ("floor.amplitude", "floor.frequency"))
    (ax,) = _panels(figure, 1)
    flight = flight_times(rec)
    _points(ax, rec, path, flight, np.isfinite(flight), ylabel="flight time t_flight [s]", fit_kind="flight-vs-amplitude")
    if path == "floor.frequency":
        f = np.unique(rec.values(path).astype(float))
        ax.plot(f, 1 / (2 * f), ":", color="grey", label="τ = 1/(2f)")
        ax.legend(fontsize=7)
    _title(figure, results, "time for the mass center to come back to its height at the tap's start")


def chosen_phases(rec: Recorded, phases: Sequence[float] | None, *, default: int) -> list[int]:
    """Indices of the recorded Poincaré phases ``phases`` (fractions of T); by default ``default``
    of them evenly spread.  SceneError for a phase the file did not record."""
    recorded = np.asarray(rec.scene.record.poincare, float)
    if phases is None:
        return sorted(set(np.linspace(0, len(recorded) - 1, min(default, len(recorded))).round().astype(int).tolist()))
    out = []
    for phase in phases:
        match = np.flatnonzero(np.isclose(recorded, phase, atol=1e-9))
        if not len(match):
            raise SceneError("--phases", phase, f"phases the file recorded (record.poincare: {', '.join(f'{p:g}' for p in recorded)})")
        out.append(int(match[0]))
    return out


def _map_groups(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> tuple[Recorded, str, list, np.ndarray]:
    rec = Recorded.from_file(results, columns)
    rec.require("--kind", poincare=True)
    path = map_parameter(rec)
    groups = rec.groups((path,))
    return rec, path, groups, _panels(figure, len(groups), columns=2)


def _one_phase(rec: Recorded, phases: Sequence[float] | None) -> int:
    if phases is not None and len(phases) != 1:
        raise SceneError("--phases", ",".join(f"{p:g}" for p in phases), "one phase for this kind")
    return chosen_phases(rec, phases, default=1)[0]


def draw_bifurcation(figure: "Figure", results: ResultsFile, columns: Sequence[int], *, phases: Sequence[float] | None = None,
                     dataset: str = "poincare_mass_center", ylabel: str = "ȳ/d") -> None:
    from .longtime import plot_bifurcation

    rec, path, groups, axes = _map_groups(figure, results, columns)
    k = _one_phase(rec, phases)
    phase = rec.scene.record.poincare[k]
    x = rec.values(path).astype(float)
    for ax, (group, mask) in zip(axes, groups):
        samples = rec.poincare[dataset][mask][:, :, k]
        found = regime_boundaries(x[mask], samples, descending=path == "floor.relaxation") if dataset == "poincare_mass_center" else None
        plot_bifurcation(ax, x[mask], samples, xlabel=_label(path), ylabel=f"{ylabel} at t = (j + {phase:g})T", boundaries=found,
                         transient=samples.shape[1] // 5)
        ax.set_title(group or "all columns", fontsize="small")
    _title(figure, results, f"Poincaré map of {ylabel} over taps {rec.poincare[dataset].shape[1] // 5 + 1}–{rec.poincare[dataset].shape[1]}"
           + (" (red: regime boundaries)" if dataset == "poincare_mass_center" else ""))


def draw_dilation_map(figure: "Figure", results: ResultsFile, columns: Sequence[int], *, phases: Sequence[float] | None = None) -> None:
    draw_bifurcation(figure, results, columns, phases=phases, dataset="poincare_dilation", ylabel="Δ = (y_N − y₁)/d")


def draw_incremental(figure: "Figure", results: ResultsFile, columns: Sequence[int], *, phases: Sequence[float] | None = None) -> None:
    from .longtime import plot_incremental_maps

    rec = Recorded.from_file(results, columns)
    rec.require("--kind poincare", poincare=True)
    path = map_parameter(rec)
    group, mask = rec.groups((path,))[0]
    chosen = chosen_phases(rec, phases, default=INCREMENTAL_MAPS)
    samples = rec.poincare["poincare_mass_center"][mask]
    axes = _panels(figure, len(chosen), columns=min(5, len(chosen)))
    plot_incremental_maps(figure, axes, rec.values(path).astype(float)[mask], samples, np.asarray(rec.scene.record.poincare), chosen,
                          xlabel=_label(path), transient=samples.shape[1] // 5)
    others = f"{group}; " if group else ""
    _title(figure, results, f"incremental Poincaré maps of ȳ/d ({others}φ as a fraction of T; choose phases with --phases, columns with --columns)")


def draw_spread(figure: "Figure", results: ResultsFile, columns: Sequence[int]) -> None:
    rec, path, groups, axes = _map_groups(figure, results, columns)
    spread = mass_center_spread(rec)
    x = rec.values(path).astype(float)
    found = {row.group: row for row in regime_rows(rec)}
    for ax, (group, mask) in zip(axes, groups):
        order = np.argsort(x[mask])
        ax.plot(x[mask][order], spread[mask][order], "o-", ms=3)
        for lo, hi in found[group].brackets:
            if np.isfinite(lo) and np.isfinite(hi):
                ax.axvline(0.5 * (lo + hi), ls="--", color="tab:red", lw=0.8)
        ax.set(xlabel=_label(path), ylabel="S_ȳ (6.1) [d]", title=group or "all columns")
    _title(figure, results, "standard deviation of ȳ/d over the taps (red: regime boundaries of the {t₁} map)")


_SERIES = ("kinetic_energy", "collisions")
for _kind in (
    PlotKind("stopping-time", "stopping time by the energy, plateau and combined criteria vs the swept N or e, with fits (Tables 4.2–4.5)",
             draw_stopping, _SERIES),
    PlotKind("collision-frequency", "binned collision frequency f_c(t) and its mean f̄_c vs the swept N or e, with fits (Figs. 4.11–4.18)",
             draw_collisions, ("collisions",)),
    PlotKind("dilation", "(ȳ/d)_max, y^d_max, 𝒦_max vs the swept a/d, f or N, quadratic fit in a/d (Table 5.1)", draw_dilation),
    PlotKind("flight-time", "flight time of the mass center vs the swept a/d or f, linear fit in a/d (Figs. 6.8–6.9)", draw_flight, ("mass_center",)),
    PlotKind("poincare", "incremental Poincaré maps of ȳ/d at chosen phases (--phases) vs the swept a/d, f or t_r (Fig. 6.22)",
             draw_incremental, ("poincare_mass_center",), options=("phases",)),
    PlotKind("bifurcation", "bifurcation diagram of ȳ/d at one phase vs the swept a/d, f or t_r, regime boundaries marked (Figs. 6.5, 6.15–6.24)",
             draw_bifurcation, ("poincare_mass_center",), options=("phases",)),
    PlotKind("dilation-map", "Poincaré map of the dilation Δ = (y_N − y₁)/d vs the swept a/d, f or t_r (Fig. 6.23)", draw_dilation_map,
             ("poincare_dilation",), options=("phases",)),
    PlotKind("s-y", "S_ȳ over the taps vs the swept a/d, f or t_r, with the regime boundaries (Figs. 6.11–6.14, Table 6.1)", draw_spread,
             ("mass_center", "poincare_mass_center")),
    series_kind("cooling", "kinetic energy, fluctuating velocity and cumulative collisions (Figs. 4.3–4.6, 4.10)",
                [Panel("kinetic_energy", "kinetic energy KE", log=True), Panel("fluctuating_velocity", "fluctuating velocity (4.4)"),
                 Panel("collisions", "cumulative collisions F_c")], optional=True),
    replace(series_kind("expansion", "free space φ, scaled kinetic energy (5.7) and, where recorded, the dilation Δ (Figs. 5.2, 5.20, 6.23)",
                        [Panel("free_space", "free space φ (5.2)"), Panel("scaled_energy", r"scaled kinetic energy $\mathcal{K}$ (5.7)"),
                         Panel("dilation", "dilation Δ = y_N − y₁")], optional=True), needs=("free_space", "scaled_energy")),
):
    register_plot_kind(_kind)
