"""The end-of-run summary: one model, rendered as a Rich table (terminal or plain text) or as JSON.

:class:`RunSummary` is built from a :class:`colsim.Result` (``colsim run``) or from a results
file (``colsim info``), so both commands show the same table.  Rows are the swept parameters and
the per-column summaries; for a few columns there is one value column per simulated column, for
a large sweep the min / median / max over columns and the list of flagged columns.  With an
ensemble (``members`` K > 1) each value is the members' mean ± the half-width of its 95 %
interval (colsim.engine.ensemble.statistics), one value column per sweep column, and a quantity whose
members spread by more than SENSITIVE_FRACTION of their mean is marked sensitive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text

from ..diagnostics import FLAG_SUMMARIES
from ..engine.ensemble import ESTIMATOR, SENSITIVE_FRACTION, Statistic, by_member, format_statistic, statistics
from ..io.results_file import ResultsFile
from ..engine.result import Result, unit_of
from .progress import format_count, format_duration

__all__ = ["RunSummary", "render_summary", "render_run_footer", "SUMMARY_COLUMNS_MAX", "FLAGGED_LISTED_MAX"]

SUMMARY_COLUMNS_MAX = 8
"""Up to this many columns the table shows every column; above, min / median / max."""
FLAGGED_LISTED_MAX = 12
"""Flagged columns listed by index below a large-sweep table."""


@dataclass(frozen=True)
class RunSummary:
    """What a run produced, in the form the summary views print.

    Attributes:
        scene_name: the scene's name.  column_count: number of columns.
        swept: per-column values of every swept parameter, shape (column,).
        dt: time step of every column [s].
        summary: per-column summaries, shape (column,) (per-sphere ones (column, particle)).
        units: SI unit of every swept parameter and summary.
        device, card, precision: where and how it ran.  wall_time, compile_time: [s].
        particle_steps: Σ N × steps done.  complete: the run reached its end.
        stopped_at, duration: simulated time reached and planned [s].
        output: the results file, if any.
        members: members K of every sweep column; the arrays above are per run (c·K + k).
    """

    scene_name: str
    column_count: int
    swept: dict[str, np.ndarray]
    dt: np.ndarray
    summary: dict[str, np.ndarray]
    units: dict[str, str]
    device: str
    card: str
    precision: str
    wall_time: float
    compile_time: float
    particle_steps: float
    complete: bool
    stopped_at: float
    duration: float
    output: str | None = None
    members: int = 1
    cluster: dict[str, Any] | None = None
    """A sharded run: ``workers`` (addresses that ran segments), ``shards``, ``retried`` (shard → reasons)."""

    @classmethod
    def from_result(cls, result: Result, *, output: str | None = None) -> "RunSummary":
        scene, info = result.scene, result.info
        swept = {k: v for k, v in result.columns.items() if k != "dt"}
        units = {**{path: scene.field_of(path).unit for path in swept}, **{name: unit_of(name) for name in result.summary}}
        return cls(scene_name=scene.name, column_count=result.column_count, swept=swept, dt=result.columns["dt"], summary=result.summary,
                   units=units, device=info.device, card=info.card, precision=info.precision, wall_time=info.wall_time,
                   compile_time=info.compile_time, particle_steps=info.particle_steps_done, complete=result.complete,
                   stopped_at=result.stopped_at, duration=info.model.duration, output=output, members=result.members,
                   cluster=None if info.cluster is None else {"workers": sorted(info.cluster.workers_used), "shards": info.cluster.shards,
                                                              "retried": {str(k): v for k, v in sorted(info.cluster.retried.items())}})

    @classmethod
    def from_file(cls, results: ResultsFile) -> "RunSummary":
        a = results.attrs
        swept = {k: v for k, v in results.columns.items() if k != "dt"}
        return cls(scene_name=results.scene_name, column_count=results.column_count, swept=swept, dt=results.columns["dt"],
                   summary=results.summary, units=results.units, device=a.get("device", "?"), card=a.get("card", "?"),
                   precision=a.get("precision", "?"), wall_time=float(a.get("wall_time", 0.0)), compile_time=float(a.get("compile_time", 0.0)),
                   particle_steps=float(a.get("particle_steps", 0.0)), complete=results.complete, stopped_at=results.stopped_at,
                   duration=float(a.get("duration", results.stopped_at)), output=str(results.path), members=results.members)

    @property
    def flagged(self) -> np.ndarray:
        """Columns flagged by a non-finite state or an overlap above 0.02 d, shape (column,)."""
        out = np.zeros(self.column_count, bool)
        for name in FLAG_SUMMARIES:
            if name in self.summary:
                out |= np.asarray(self.summary[name]) > 0
        return out

    @property
    def unstable(self) -> np.ndarray:
        """Columns run with a dt above the leap-frog stability limit (``run.allow_unstable``)."""
        return np.asarray(self.summary["dt_unstable"]) > 0 if "dt_unstable" in self.summary else np.zeros(self.column_count, bool)

    @property
    def sweep_column_count(self) -> int:
        """Sweep columns (column_count // members)."""
        return self.column_count // self.members

    def statistics(self) -> dict[str, Statistic]:
        """Every summary's ensemble statistics per sweep column."""
        return {name: statistics(values, self.members) for name, values in self.summary.items()}

    @property
    def scalars(self) -> dict[str, np.ndarray]:
        """The per-column summaries (per-sphere ones left out)."""
        return {k: np.asarray(v) for k, v in self.summary.items() if np.ndim(v) == 1}

    def stopped_text(self) -> str:
        if self.complete:
            return f"{self.stopped_at:.4g} s (complete)"
        return f"stopped at t = {self.stopped_at:.4g} s of {self.duration:.4g} s (incomplete)"

    def to_json(self) -> dict[str, Any]:
        """The summary as JSON-ready data; NaN becomes null."""
        return {
            "scene": self.scene_name, "column_count": self.column_count, "complete": self.complete, "stopped_at": self.stopped_at,
            "duration": self.duration, "output": self.output, "device": self.device, "card": self.card, "precision": self.precision,
            "wall_time": self.wall_time, "compile_time": self.compile_time, "particle_steps": self.particle_steps,
            "columns": {path: {"units": {**self.units, "dt": "s"}.get(path, ""), "values": _json(v)} for path, v in {**self.swept, "dt": self.dt}.items()},
            "summary": {name: {"units": self.units.get(name, ""), "values": _json(v)} for name, v in self.summary.items()},
            "flagged": np.flatnonzero(self.flagged).tolist(),
            "members": self.members,
            **({"statistics": self._statistics_json()} if self.members > 1 else {}),
            **({"cluster": self.cluster} if self.cluster is not None else {}),
        }

    def _statistics_json(self) -> dict[str, Any]:
        """Per summary: units, estimator and, per sweep column, mean, std, sem, ci95_low, ci95_high, members, sensitive."""
        return {name: {"units": self.units.get(name, ""), "estimator": ESTIMATOR, "sensitive_fraction": SENSITIVE_FRACTION,
                       "columns": [stat.column(c) for c in range(self.sweep_column_count)]}
                for name, stat in self.statistics().items()}


def render_summary(s: RunSummary) -> Group:
    """The summary table and, below it, how the run went."""
    if s.members > 1 and s.sweep_column_count <= SUMMARY_COLUMNS_MAX:
        return Group(*_ensemble_table(s), render_run_footer(s))
    if s.members > 1:  # a large sweep of ensembles: the min / median / max over columns of the members' means
        means = replace(s, column_count=s.sweep_column_count, members=1, swept={k: np.asarray(v)[:: s.members] for k, v in s.swept.items()},
                        dt=np.asarray(s.dt)[:: s.members], summary={k: stat.mean for k, stat in s.statistics().items()},
                        scene_name=f"{s.scene_name} (means of {s.members} members)")
        sensitive = {k: int(stat.sensitive.sum()) for k, stat in s.statistics().items() if np.ndim(stat.sensitive) == 1 and stat.sensitive.any()}
        note = "sensitive (members spread > 1% of their mean) in: " + ", ".join(f"{k} ({n} of {s.sweep_column_count} columns)" for k, n in sensitive.items())
        return Group(_statistics_table(means), *([Text(note, style="dim")] if sensitive else []), render_run_footer(s))
    table = _per_column_table(s) if s.column_count <= SUMMARY_COLUMNS_MAX else _statistics_table(s)
    parts: list[Any] = [table]
    flagged = np.flatnonzero(s.flagged)
    if s.column_count > SUMMARY_COLUMNS_MAX and len(flagged):
        listed = ", ".join(f"#{i}" + _column_label(s, i) for i in flagged[:FLAGGED_LISTED_MAX])
        more = f" and {len(flagged) - FLAGGED_LISTED_MAX} more" if len(flagged) > FLAGGED_LISTED_MAX else ""
        reasons = "overlap > 0.02 d, non-finite or unstable dt" if s.unstable.any() else "overlap > 0.02 d or non-finite"
        parts.append(Text(f"flagged ({reasons}): {len(flagged)} of {s.column_count} columns: {listed}{more}", style="bold red"))
    parts.append(render_run_footer(s))
    return Group(*parts)


def _table(title: str, s: RunSummary) -> Table:
    table = Table(box=box.SIMPLE_HEAD, title=Text(title), title_justify="left", pad_edge=False)
    table.add_column("quantity", no_wrap=True, min_width=max(len(name) for name in ("quantity", *s.swept, *s.scalars)))
    table.add_column("unit", no_wrap=True)
    return table


def _per_column_table(s: RunSummary) -> Table:
    table = _table(f"{s.scene_name}: summary", s)
    for i in range(s.column_count):
        table.add_column(f"#{i}", justify="right")
    for k, (path, values) in enumerate(s.swept.items()):
        table.add_row(*_texts(path, _unit(s, path), *[_fmt(v) for v in values]), style="cyan", end_section=k == len(s.swept) - 1)
    for name, values in s.scalars.items():
        table.add_row(*_texts(name, _unit(s, name), *[_fmt(v) for v in values]))
    if any(name in s.summary for name in FLAG_SUMMARIES):
        table.add_row("flagged", "", *[Text("yes", style="bold red") if f else "no" for f in s.flagged])
    return table


def _ensemble_table(s: RunSummary) -> list[Any]:
    """Per sweep column, every summary as mean ± half-width of its 95 % interval over the members."""
    table = _table(f"{s.scene_name}: summary, {s.members} members per column (mean ± 95 % interval of the mean)", s)
    for i in range(s.sweep_column_count):
        table.add_column(f"#{i}", justify="right")
    for k, (path, values) in enumerate(s.swept.items()):
        table.add_row(*_texts(path, _unit(s, path), *[_fmt(v) for v in np.asarray(values)[:: s.members]]), style="cyan",
                      end_section=k == len(s.swept) - 1)
    marked = False
    for name, values in s.scalars.items():
        stat = statistics(values, s.members)
        cells = []
        for c in range(s.sweep_column_count):
            text = format_statistic(float(stat.mean[c]), float(stat.half_width[c]))
            if stat.members[c] < s.members:
                text += f" ({int(stat.members[c])}/{s.members})"
            if stat.sensitive[c]:
                text += " ~"
                marked = True
            cells.append(Text(text, style="yellow" if stat.sensitive[c] else ""))
        table.add_row(Text(name), Text(_unit(s, name)), *cells)
    if any(name in s.summary for name in FLAG_SUMMARIES):
        flagged = by_member(s.flagged, s.members).sum(axis=1)
        table.add_row("flagged", "", *[Text(f"{n} of {s.members}", style="bold red") if n else "no" for n in flagged])
    parts: list[Any] = [table]
    notes = [f"Student-t interval over the members with a value ((n/{s.members}): only n of them have one)"]
    if marked:
        notes.append(f"~ sensitive: the members spread by more than {SENSITIVE_FRACTION:.0%} of their mean: one trajectory's value "
                     "is a single draw, only the ensemble's is a property of the column (docs/ensembles.md)")
    parts.extend(Text(note, style="dim") for note in notes)
    return parts


def _statistics_table(s: RunSummary) -> Table:
    table = _table(f"{s.scene_name}: summary over {s.column_count} columns", s)
    for name in ("min", "median", "max", "NaN"):
        table.add_column(name, justify="right")
    for k, (path, values) in enumerate(s.swept.items()):
        table.add_row(*_texts(path, _unit(s, path), *_statistics(values)), style="cyan", end_section=k == len(s.swept) - 1)
    for name, values in s.scalars.items():
        table.add_row(*_texts(name, _unit(s, name), *_statistics(values)))
    return table


def render_run_footer(s: RunSummary, *, extra: tuple[tuple[str, str], ...] = ()) -> Table:
    """How the run went: columns, device, precision, dt, simulated time, wall time, output (and ``extra`` rows)."""
    grid = Table.grid(padding=(0, 2))
    swept = f" (swept: {', '.join(s.swept)})" if s.swept else ""
    dt_min, dt_max = float(np.min(s.dt)), float(np.max(s.dt))
    dt = f"{dt_min:.4g} s" if math.isclose(dt_min, dt_max, rel_tol=1e-12) else f"{dt_min:.4g} … {dt_max:.4g} s"
    rate = f", {format_count(s.particle_steps / s.wall_time)} particle-steps/s" if s.wall_time > 0 else ""
    columns = f"{s.sweep_column_count} × {s.members} members{swept}" if s.members > 1 else f"{s.column_count}{swept}"
    rows = [("columns", columns), ("device", f"{s.device} ({s.card})"), ("precision", s.precision), ("dt", dt),
            ("simulated", s.stopped_text()),
            ("wall time", f"{format_duration(s.wall_time)} (+ {format_duration(s.compile_time)} kernel set-up){rate}")]
    unstable = int(s.unstable.sum())
    if unstable:
        rows.append(("stability", f"dt above the leap-frog stability limit in {unstable} of {s.column_count} columns "
                                  "(run.allow_unstable = true): their results are not trustworthy"))
    if s.cluster is not None:
        retried = s.cluster["retried"]
        why = "; ".join(f"shard {k}: {', '.join(reasons)}" for k, reasons in retried.items())
        rows.append(("cluster", f"{len(s.cluster['workers'])} workers ran {s.cluster['shards']} shards; "
                                + (f"{len(retried)} shards retried ({why})" if retried else "no shard retried")))
    if s.output:
        rows.append(("output", s.output))
    rows.extend(extra)
    styles = {"simulated": "" if s.complete else "bold yellow", "stability": "bold red", "cluster": "yellow" if s.cluster and s.cluster["retried"] else ""}
    for key, value in rows:
        grid.add_row(Text(key, style="bold"), Text(value, style=styles.get(key, "")))
    return grid


def _statistics(values: np.ndarray) -> list[str]:
    values = np.asarray(values)
    if values.dtype.kind not in "fiub":
        distinct = list(dict.fromkeys(str(v) for v in values))
        return ["", ", ".join(distinct), "", ""]
    values = values.astype(float)
    finite = values[~np.isnan(values)]
    nan = str(int(np.isnan(values).sum()))
    if not len(finite):
        return ["", "", "", nan]
    return [_fmt(finite.min()), _fmt(float(np.median(finite))), _fmt(finite.max()), nan]


def _column_label(s: RunSummary, index: int) -> str:
    if not s.swept:
        return ""
    return " (" + ", ".join(f"{path}={_fmt(values[index])}" for path, values in s.swept.items()) + ")"


def _texts(*cells: str) -> list[Text]:
    """Cells as Text, so that brackets in names, units or values are not read as Rich markup."""
    return [Text(cell) for cell in cells]


def _unit(s: RunSummary, name: str) -> str:
    return s.units.get(name, "")


def _fmt(value: Any) -> str:
    if isinstance(value, (str, np.str_)):
        return str(value)
    value = float(value)
    if math.isnan(value):
        return "nan"
    if value.is_integer() and abs(value) < 1e9:
        return str(int(value))
    return f"{value:.4g}"


def _json(values: np.ndarray) -> list[Any]:
    values = np.asarray(values)
    if values.dtype.kind not in "fiub":
        return [str(v) for v in values.tolist()]
    return np.where(np.isnan(values.astype(float)), None, values.astype(float)).tolist()
