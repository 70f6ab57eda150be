"""``colsim analyse``: the dissertation's fits and regime boundaries of a swept run's results file.

``--fit KIND`` (repeatable) fits every group of columns that share the values of the other swept
parameters and prints, per group, quantity and form, the coefficients with their 95% intervals,
R² and the points used; ``--regimes`` locates the periodic → transition → period doubling →
chaos boundaries of the Poincaré map (Table 6.1).  ``--json FILE`` writes the same rows.
"""

from __future__ import annotations

import argparse
import json
import sys

from rich.console import Group
from rich.text import Text

from ..analysis.recorded import Recorded
from ..analysis.sweep_fits import FIT_KINDS, fit_sweep, regime_rows
from ..errors import SceneError
from ..io.results_file import read_results
from ..ui import make_console, show
from ..ui.analyse import render_fits, render_regimes
from .common import output_path, parse_columns
from .outputs import JSON, check_outputs

__all__ = ["register", "analyse"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "analyse", help="fits with 95%% intervals and regime boundaries of a swept run (dissertation ch. 4–6)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Fit the dissertation's forms to a swept run's results file, one fit per group of columns sharing the other swept "
                    "values, and locate the regime boundaries of its Poincaré map.\n\nfits:\n"
                    + "\n".join(f"  {k.name:26s} {k.description}" for k in FIT_KINDS.values()))
    parser.add_argument("results", metavar="OUT.h5", help="a results file written by colsim run")
    parser.add_argument("--fit", action="append", default=[], metavar="KIND", help=f"a fit (repeatable): {', '.join(FIT_KINDS)}")
    parser.add_argument("--regimes", action="store_true", help="regime boundaries of the Poincaré map along the swept a/d, f or t_r (Table 6.1)")
    parser.add_argument("--phase", type=int, default=0, metavar="K", help="index of the Poincaré phase the regimes are read at (default 0: {t₁})")
    parser.add_argument("--columns", metavar="LIST", help="columns to use, e.g. 0-19 (default: all)")
    parser.add_argument("--json", metavar="FILE", help="also write the rows as JSON")
    parser.set_defaults(func=analyse)


def analyse(args: argparse.Namespace) -> int:
    if not args.fit and not args.regimes:
        raise SceneError("--fit", "(none)", f"at least one --fit KIND ({', '.join(FIT_KINDS)}) or --regimes")
    unknown = [name for name in args.fit if name not in FIT_KINDS]
    if unknown:
        raise SceneError("--fit", ", ".join(unknown), f"one of {', '.join(FIT_KINDS)}")
    json_path = output_path(args.json, option="--json") if args.json is not None else None
    if json_path is not None:
        check_outputs({"--json": (json_path, JSON)}, inputs=[args.results])
    results = read_results(args.results)
    rec = Recorded.from_file(results, parse_columns(args.columns, results.column_count))
    record: dict[str, object] = {"results": str(results.path), "columns": [int(c) for c in rec.columns], "fits": {}, "regimes": None}
    shown = []
    for name in dict.fromkeys(args.fit):
        rows = [row.as_dict() for row in fit_sweep(rec, name)]
        record["fits"][name] = rows
        shown += [render_fits(f"{name}: {FIT_KINDS[name].description}; x = {FIT_KINDS[name].x_label}", rows), Text("")]
    if args.regimes:
        phases = rec.poincare.get("poincare_mass_center", None)
        if phases is not None and not 0 <= args.phase < phases.shape[2]:
            raise SceneError("--phase", args.phase, f"a phase index in [0, {phases.shape[2] - 1}] (the file holds {phases.shape[2]} phases)")
        rows = [row.as_dict() for row in regime_rows(rec, phase=args.phase)]
        record["regimes"] = rows
        shown.append(render_regimes(rows))
    if json_path is not None:
        json_path.write_text(json.dumps(record, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    show(make_console(sys.stdout), Group(Text(f"{results.scene_name}: {rec.column_count} columns of {results.path}"), Text(""), *shown))
    return 0
