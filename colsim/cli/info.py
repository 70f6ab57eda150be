"""``colsim info``: what a results file holds — provenance, datasets, and the run's summary."""

from __future__ import annotations

import argparse
import sys

from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text

from ..io.results_file import ResultsFile, read_results, verify_results
from ..ui import RunSummary, make_console, render_summary, show

__all__ = ["register", "info"]

PROVENANCE = ("status", "command", "scene_origin", "colsim_version", "warp_version", "device", "card", "precision", "start_time", "end_time")
"""Root attributes shown first, in this order."""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("info", help="show what a results file holds", description="Show the provenance, datasets and summary of a results file.")
    parser.add_argument("results", metavar="OUT.h5", help="a results file written by colsim run")
    parser.set_defaults(func=info)


def info(args: argparse.Namespace) -> int:
    results = read_results(args.results)
    problem = verify_results(args.results)
    show(make_console(sys.stdout), Group(_provenance(results, problem), Text(""), _datasets(results), Text(""),
                                         render_summary(RunSummary.from_file(results))))
    if problem is not None and results.format_version >= 2:
        print(f"colsim: error: {results.path}: integrity check failed: {problem}", file=sys.stderr)
        return 2
    return 0


def _provenance(results: ResultsFile, problem: str | None) -> Table:
    grid = Table.grid(padding=(0, 2))
    grid.add_row(Text("file", style="bold"), Text(str(results.path)))
    if problem is None:
        grid.add_row(Text("integrity", style="bold"), Text("verified (scene, every series segment, checkpoint and summaries match their digests)"))
    else:
        grid.add_row(Text("integrity", style="bold"), Text(f"NOT verified: {problem}", style="bold red"))
    for key in PROVENANCE:
        if key in results.attrs:
            grid.add_row(Text(key, style="bold"), Text(str(results.attrs[key])))
    if results.checkpoint:
        grid.add_row(Text("checkpoint", style="bold"), Text(checkpoint_text(results)))
    return grid


def checkpoint_text(results: ResultsFile) -> str:
    """Where the checkpoint stands, in the run's own time: the sample index j is the next sample
    to take (its state is one interval past the last sample written), so a complete run's
    checkpoint is reported as the run's end, not j × interval."""
    index = int(results.checkpoint["sample_index"])
    if results.complete:
        return f"the run's end, t = {results.stopped_at:g} s (all {index} samples written)"
    last = f"samples 0 … {index - 1} written" if index > 0 else "no sample written yet"
    return f"t = {results.checkpoint['time']:g} s ({last}); continue with: colsim resume {results.path}"


def _datasets(results: ResultsFile) -> Table:
    table = Table(box=box.SIMPLE_HEAD, title=Text("datasets"), title_justify="left", pad_edge=False)
    for name in ("dataset", "shape", "units"):
        table.add_column(name, no_wrap=True)
    k = results.members
    lead = (results.column_count // k, k) if k > 1 else (results.column_count,)  # the file's member axis

    def stored(values) -> tuple[int, ...]:
        return (*lead, *values.shape[1:])

    with_shape = [("/series/time", results.time.shape)]
    with_shape += [(f"/series/{name}", (*lead, len(results.time))) for name in results.series_names]
    with_shape += [(f"/columns/{name}", lead[:1]) for name in results.columns]
    with_shape += [(f"/summary/{name}", stored(values)) for name, values in results.summary.items()]
    with_shape += [(f"/poincare/{name}", stored(values)) for name, values in results.poincare.items()]
    if k > 1:
        with_shape += [(f"/statistics/{name}/{{mean, std, sem, ci95_low, ci95_high, members, sensitive}}", (lead[0], *values.shape[1:]))
                       for name, values in results.summary.items()]
    for path, shape in with_shape:
        name = path.split("/")[2] if path.startswith("/statistics/") else path.rsplit("/", 1)[1]
        table.add_row(Text(path), Text(" × ".join(str(n) for n in shape)), Text(results.units.get(name, "")))
    return table
