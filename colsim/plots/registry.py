"""The plot kinds ``colsim plot --kind`` offers, and how a figure is made and saved.

A kind is a name, a one-line description and a ``draw(figure, results, columns)`` function that
fills a Matplotlib figure from a results file.  Modules register their kinds with
:func:`register_plot_kind` (the built-in series plots do so in :mod:`colsim.plots.series`;
analyses add theirs the same way).  Figures are plain :class:`matplotlib.figure.Figure` objects
saved through the Agg renderer: no pyplot, no display.  Declaring kinds does not import
Matplotlib (it costs 0.4 s at start-up); drawing does.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..diagnostics import series_base
from ..errors import SceneError
from ..io.results_file import ResultsFile

__all__ = ["PlotKind", "register_plot_kind", "plot_kinds", "get_plot_kind", "plot"]

FIGURE_SIZE = (7.5, 4.6)
"""Figure size [inch]."""
FIGURE_DPI = 150


@dataclass(frozen=True)
class PlotKind:
    """One kind of figure.

    Attributes:
        name: the ``--kind`` value, e.g. ``"mass-center"``.
        description: one line for ``colsim plot --help`` and the figure title.
        draw: ``draw(figure, results, columns, **options)`` fills ``figure`` with the given columns
            of ``results``; raises :class:`colsim.SceneError` when the file lacks what it needs.
        needs: summaries, series and Poincaré samples the file must hold (checked before drawing;
            a per-sphere series such as ``sphere_force`` is held when any ``sphere_force_<k>`` is).
        made_by: the command whose results files hold them, for the error message.
        options: names of the keyword options ``draw`` takes besides (e.g. ``"phases"``).
    """

    name: str
    description: str
    draw: Callable[..., None]
    needs: tuple[str, ...] = ()
    made_by: str = ""
    options: tuple[str, ...] = ()

    def check(self, results: ResultsFile) -> None:
        """SceneError naming what ``results`` lacks of :attr:`needs`."""
        held = set(results.summary) | set(results.series_names) | {series_base(name) for name in results.series_names} | set(results.poincare)
        missing = [name for name in self.needs if name not in held]
        if missing:
            hint = f"; results files of {self.made_by} hold them" if self.made_by else ""
            raise SceneError("--kind", self.name, f"needs {', '.join(missing)}, which {results.path} lacks{hint}")


_KINDS: dict[str, PlotKind] = {}


def register_plot_kind(kind: PlotKind) -> PlotKind:
    """Add a kind; a second kind with the same name is refused."""
    if kind.name in _KINDS:
        raise ValueError(f"plot kind {kind.name!r} is already registered")
    _KINDS[kind.name] = kind
    return kind


def plot_kinds() -> dict[str, PlotKind]:
    """Every registered kind by name."""
    return dict(_KINDS)


def get_plot_kind(name: str) -> PlotKind:
    try:
        return _KINDS[name]
    except KeyError:
        raise SceneError("--kind", name, f"one of {', '.join(sorted(_KINDS))}") from None


def plot(results: ResultsFile, kind: str, *, columns: Sequence[int], output: str | Path, options: Mapping[str, Any] | None = None) -> Path:
    """Draw ``kind`` for ``columns`` of ``results`` and save it as ``output`` (PNG, or any format
    Matplotlib knows from the suffix); ``options`` go to kinds that take them (:attr:`PlotKind.options`)."""
    from matplotlib.figure import Figure

    chosen = get_plot_kind(kind)
    given = {name: value for name, value in (options or {}).items() if value is not None}
    for name in given:
        if name not in chosen.options:
            takers = sorted(k.name for k in _KINDS.values() if name in k.options)
            value = given[name]
            shown = ",".join(f"{v:g}" for v in value) if isinstance(value, (tuple, list)) else value
            raise SceneError(f"--{name}", shown, f"an option of --kind {', '.join(takers)} only (not {kind})")
    chosen.check(results)
    figure = Figure(figsize=FIGURE_SIZE, layout="constrained")
    chosen.draw(figure, results, columns, **given)
    output = Path(output)
    figure.savefig(output, dpi=FIGURE_DPI)
    return output
