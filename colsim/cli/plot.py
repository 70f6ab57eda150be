"""``colsim plot``: a figure from a results file, one line per column, keyed to the sweep."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..io.results_file import read_results
from ..plots import plot as draw
from ..plots import plot_kinds
from ..errors import SceneError
from .common import output_path, parse_columns
from .outputs import IMAGE, check_outputs

__all__ = ["register", "plot"]


def register(subparsers: argparse._SubParsersAction) -> None:
    kinds = plot_kinds()
    parser = subparsers.add_parser(
        "plot", help="plot a results file", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Draw a figure from a results file.\n\nkinds:\n" + "\n".join(f"  {k.name:16s} {k.description}" for k in kinds.values()))
    parser.add_argument("results", metavar="OUT.h5", help="a results file written by colsim run")
    parser.add_argument("--kind", required=True, choices=sorted(kinds), metavar="KIND", help=f"one of: {', '.join(sorted(kinds))}")
    parser.add_argument("--columns", metavar="LIST", help="columns to draw, e.g. 0,2,5-7 (default: all)")
    parser.add_argument("-o", "--output", metavar="FILE.png", help="image file (default: <results stem>_<kind>.png in the current directory)")
    parser.add_argument("--phases", metavar="LIST", help="Poincaré phases to draw as fractions of the tap period, e.g. 0,0.5 "
                                                         "(kinds poincare, bifurcation, dilation-map; default: an even spread, or the first)")
    parser.set_defaults(func=plot)


def plot(args: argparse.Namespace) -> int:
    output = output_path(f"{Path(args.results).stem}_{args.kind}.png" if args.output is None else args.output, option="--output")
    check_outputs({"--output": (output, IMAGE)}, inputs=[args.results])
    results = read_results(args.results)
    columns = parse_columns(args.columns, results.column_count)
    print(draw(results, args.kind, columns=columns, output=output, options={"phases": _phases(args.phases)}))
    return 0


def _phases(text: str | None) -> tuple[float, ...] | None:
    if text is None:
        return None
    try:
        values = tuple(float(part) for part in text.split(",") if part.strip())
    except ValueError:
        values = ()
    if not values:
        raise SceneError("--phases", text, "a comma-separated list of phases as fractions of the tap period, e.g. 0,0.5")
    return values
