"""Does the default run's summary reproduce across CPU models, devices and precisions?

``run`` simulates the built-in default scene (its [ensemble]: 16 members per column, gaps
perturbed by 1e-3 d) on each device × precision asked for, and writes, per run, the machine
(CPU model, card), the ensemble statistics of every summary (mean, 95 % interval, members with
a value) and member 0's value (the single unperturbed trajectory).  ``compare`` reads such
records (from several machines) and checks, for every pair of runs, every quantity and every
column, that the printed intervals agree (they overlap: |m₁ − m₂| ≤ h₁ + h₂, or both values
are equal where there is no spread), and how often the single trajectory differs.

    python bench/ensemble_portability.py run --device cpu --precision float64 --precision float32 -o here.json
    python bench/ensemble_portability.py compare here.json device.json -o bench/results/ensemble_portability.json
"""

from __future__ import annotations

import argparse
import importlib.resources
import itertools
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import colsim
from colsim.engine.ensemble import ESTIMATOR, format_statistic, statistics
from colsim.machine import machine_info

DEFAULT_SCENE = "scenes/default.toml"


def default_scene(members: int | None, size: float | None) -> colsim.Scene:
    with importlib.resources.as_file(importlib.resources.files("colsim") / DEFAULT_SCENE) as path:
        scene = colsim.load_scene(path)
    if members is not None:
        scene = scene.with_value("ensemble.members", members)
    if size is not None:
        scene = scene.with_value("ensemble.size", size)
    return scene


def run_one(scene: colsim.Scene, device: str, precision: str) -> dict[str, Any]:
    started = time.perf_counter()
    result = colsim.simulate(scene, device=device, precision=precision)
    total = time.perf_counter() - started
    k = result.members
    quantities = {}
    for name, values in result.summary.items():
        if np.ndim(values) != 1:
            continue
        stat = statistics(values, k)
        quantities[name] = {
            "mean": _num(stat.mean), "half_width": _num(stat.half_width), "ci95_low": _num(stat.ci95_low), "ci95_high": _num(stat.ci95_high),
            "members": stat.members.tolist(), "sensitive": stat.sensitive.tolist(), "member0": _num(result.by_member(values)[:, 0]),
            "printed": [format_statistic(m, h) for m, h in zip(stat.mean, stat.half_width)],
        }
    return {"device": result.info.device, "card": result.info.card, "precision": precision, "members": k,
            "columns": {p: np.asarray(v)[::k].tolist() for p, v in result.columns.items() if p != "dt"},
            "wall_time": result.info.wall_time, "compile_time": result.info.compile_time, "total_seconds": total,
            "quantities": quantities}


def _num(values: np.ndarray) -> list[float | None]:
    return [None if not math.isfinite(float(v)) else float(v) for v in np.asarray(values, dtype=float)]


def agree(a: dict[str, Any], b: dict[str, Any], c: int) -> bool:
    """Whether two runs' printed intervals of one quantity agree in column ``c``."""
    m1, m2, h1, h2 = a["mean"][c], b["mean"][c], a["half_width"][c], b["half_width"][c]
    if m1 is None or m2 is None:
        return m1 is None and m2 is None
    if h1 is None or h2 is None:  # fewer than two members with a value: nothing to compare against
        return False
    return abs(m1 - m2) <= h1 + h2 or (h1 == h2 == 0 and m1 == m2)


def compare(records: list[dict[str, Any]]) -> dict[str, Any]:
    runs = [dict(run, machine=record["machine"]["cpu_model"], hostname=record["machine"]["hostname"]) for record in records for run in record["runs"]]
    pairs = []
    for a, b in itertools.combinations(runs, 2):
        disagreements, single_differs, single_total, compared = [], 0, 0, 0
        for name, qa in a["quantities"].items():
            qb = b["quantities"].get(name)
            if qb is None:
                continue
            for c in range(len(qa["mean"])):
                compared += 1
                if not agree(qa, qb, c):
                    disagreements.append(f"{name} #{c}: {qa['printed'][c]} vs {qb['printed'][c]}")
                single_total += 1
                single_differs += qa["member0"][c] != qb["member0"][c]
        pairs.append({"a": _label(a), "b": _label(b), "compared": compared, "disagree": len(disagreements), "disagreements": disagreements,
                      "member0_differs": single_differs, "member0_compared": single_total})
    return {"runs": [{k: v for k, v in run.items()} for run in runs], "pairs": pairs, "estimator": ESTIMATOR,
            "criterion": "intervals agree when they overlap: |mean_a - mean_b| <= half_a + half_b (95 % Student-t half-widths), "
                         "or both are NaN; a quantity with fewer than two finite members disagrees"}


def markdown(out: dict[str, Any]) -> str:
    """Every run's printed `mean ± half-width` per quantity and column, and the pairs' agreement."""
    runs = out["runs"]
    heads = [_label(r).replace(" / ", ", ") for r in runs]
    lines = ["| quantity | column | " + " | ".join(heads) + " |", "|---|---|" + "---|" * len(runs)]
    first = runs[0]
    for name, q in first["quantities"].items():
        if name in ("nonfinite", "force_negative", "dt_unstable", "overlap_flagged"):
            continue
        for c in range(len(q["mean"])):
            cells = [r["quantities"][name]["printed"][c] + ("" if r["quantities"][name]["members"][c] == r["members"] else
                                                             f" ({r['quantities'][name]['members'][c]}/{r['members']})") for r in runs]
            lines.append(f"| {name} | #{c} | " + " | ".join(cells) + " |")
    lines += ["", "| run a | run b | intervals agree | member 0 (one trajectory) differs |", "|---|---|---|---|"]
    for pair in out["pairs"]:
        lines.append(f"| {pair['a']} | {pair['b']} | {pair['compared'] - pair['disagree']} of {pair['compared']} | "
                     f"{pair['member0_differs']} of {pair['member0_compared']} |")
    return "\n".join(lines) + "\n"


def _label(run: dict[str, Any]) -> str:
    build = f" / Warp CPU flags {run['warp_cpu_flags']}" if "warp_cpu_flags" in run else ""
    return f"{run['machine']} / {run['device']} / {run['precision']} / seed {run.get('seed', 0)}{build}"


def _build(device: str) -> dict[str, str]:
    """The Warp CPU flags of a CPU run made under bench/suite_other_codegen.sh's build (another
    rounding of every trajectory on the same machine), else nothing."""
    flags = os.environ.get("COLSIM_WARP_CPU_FLAGS")
    return {"warp_cpu_flags": flags} if flags is not None and device == "cpu" else {}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the default scene on each device × precision")
    r.add_argument("--device", action="append", default=[], help="cpu, cuda:0 (repeatable; default cpu)")
    r.add_argument("--precision", action="append", default=[], help="float64, float32 (repeatable; default both)")
    r.add_argument("--members", type=int, help="override ensemble.members")
    r.add_argument("--size", type=float, help="override ensemble.size")
    r.add_argument("--seed", type=int, action="append", default=[], help="ensemble.seed (repeatable: one run per seed; another seed draws "
                   "other members, the strongest stand-in for another machine, whose last-bit differences also draw other trajectories)")
    r.add_argument("--notes", default="")
    r.add_argument("-o", "--output", required=True)
    c = sub.add_parser("compare", help="compare run records (of several machines)")
    c.add_argument("records", nargs="+")
    c.add_argument("-o", "--output", required=True)
    c.add_argument("--markdown", help="also write the printed values of every run side by side as a Markdown table")
    args = parser.parse_args(argv)
    if args.command == "run":
        scene = default_scene(args.members, args.size)
        runs = []
        for seed in args.seed or [scene.ensemble.seed]:
            seeded = scene.with_value("ensemble.seed", seed)
            for device in args.device or ["cpu"]:
                for precision in args.precision or ["float64", "float32"]:
                    runs.append({**run_one(seeded, device, precision), "seed": seed, **_build(device)})
                    print(f"{runs[-1]['card']} {precision} seed {seed}: {runs[-1]['wall_time']:.2f} s stepping, {runs[-1]['total_seconds']:.2f} s in all",
                          file=sys.stderr)
        ensemble = scene.ensemble
        record = {"format": "colsim-ensemble-portability", "machine": machine_info((args.device or ["cpu"])[-1]), "notes": args.notes,
                  "scene": "the built-in default scene", "ensemble": {"members": ensemble.members, "perturb": ensemble.perturb, "size": ensemble.size,
                                                                      "seed": ensemble.seed}, "runs": runs}
        Path(args.output).write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
        return 0
    records = [json.loads(Path(p).read_text(encoding="utf-8")) for p in args.records]
    out = compare(records)
    out["ensemble"] = records[0]["ensemble"]
    out["machines"] = [record["machine"] for record in records]
    Path(args.output).write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    if args.markdown:
        Path(args.markdown).write_text(markdown(out), encoding="utf-8")
    print(f"{'run a':80s}  {'run b':80s}  intervals agree   member 0 differs")
    for pair in out["pairs"]:
        print(f"{pair['a']:80s}  {pair['b']:80s}  {pair['compared'] - pair['disagree']:3d} of {pair['compared']:3d}       "
              f"{pair['member0_differs']:3d} of {pair['member0_compared']}")
        for line in pair["disagreements"]:
            print(f"    disagrees: {line}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
