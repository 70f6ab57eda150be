"""One GPU visit: the examples in float64 on the card (compared with the CPU afterwards), then
throughput of 1-thread-per-column kernels.

On the CUDA machine:   python bench/gpu_visit.py --out DIR      (writes gpu_scenes.npz, gpu_visit.json)
Back on a CPU machine: python bench/gpu_visit.py --compare DIR  (runs the same scenes on the CPU)
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import warp as wp

import colsim

ROOT = Path(__file__).resolve().parents[1]


SCENES = (("examples/drop_single_ball.toml", None), ("examples/wave_bilinear.toml", None),
          ("examples/tap_sweep_amplitude.toml", 0.1), ("colsim/scenes/default.toml", None))
"""Scenes compared between CPU and GPU (path, shortened duration or None)."""


def run_scene(path: str, duration: float | None, device: str) -> dict[str, np.ndarray]:
    """Series and summaries of one example in float64 on ``device``, flattened for an .npz file."""
    scene = colsim.load_scene(ROOT / path)
    if duration is not None:
        scene = scene.with_value("run.duration", duration)
    result = colsim.simulate(scene, device=device, precision="float64")
    arrays = {"time": result.time, **{f"series/{k}": v for k, v in result.series.items()}}
    arrays.update({f"summary/{k}": v for k, v in result.summary.items()})
    return arrays


def compare(cpu: dict[str, np.ndarray], gpu: dict[str, np.ndarray], *, window: float = 0.1, tolerance: float = 1e-9) -> dict[str, float]:
    """Largest difference of each kind relative to the largest magnitude of the quantity: over the
    whole run, over the first ``window`` seconds [s], and the first time [s] a series differs by
    more than ``tolerance`` (relative) — the dynamics of a tapped column are chaotic, so rounding
    differences grow, and the whole-run difference measures the chaos, not the agreement."""
    time = cpu["time"]
    early = time <= window
    out = {"series_max_rel_diff": 0.0, "summary_max_rel_diff": 0.0, "series_max_rel_diff_window": 0.0, "first_time_above_tolerance": float("inf")}
    for key, a in cpu.items():
        if key == "time":
            continue
        b = gpu[key]
        ok = np.isfinite(a) & np.isfinite(b)
        if not ok.any():
            continue
        scale = np.max(np.abs(a[ok])) or 1.0
        kind = "series_max_rel_diff" if key.startswith("series/") else "summary_max_rel_diff"
        out[kind] = max(out[kind], float(np.max(np.abs(a[ok] - b[ok])) / scale))
        if key.startswith("series/"):
            diff = np.where(ok, np.abs(a - b), 0.0) / scale  # (column, sample)
            out["series_max_rel_diff_window"] = max(out["series_max_rel_diff_window"], float(diff[:, early].max()))
            above = np.nonzero(diff.max(axis=0) > tolerance)[0]
            if above.size:
                out["first_time_above_tolerance"] = min(out["first_time_above_tolerance"], float(time[above[0]]))
    return out


def throughput(columns: int, precision: str, *, law_file: str | None = None, duration: float = 0.05, particles: int = 20, device: str = "cuda:0") -> dict:
    law = "walton_braun"
    if law_file:
        law = colsim.load_plugin(ROOT / law_file)[0].name
    scene = colsim.Scene.from_dict({
        "column": {"particles": particles},
        "contact": {"law": law, "k1": 2.8e5, "restitution": 0.9},
        "floor": {"motion": "taps", "amplitude": 0.5, "frequency": 10.0, "taps": 1},
        "run": {"duration": duration, "precision": precision},
        "record": {"interval": duration / 5, "series": [], "summary": []},
        "sweep": {"floor.amplitude": list(np.linspace(0.3, 0.7, columns))},
    })
    colsim.simulate(scene.with_value("run.duration", duration / 5), device=device)  # compile + warm-up
    result = colsim.simulate(scene, device=device, chunk_seconds=10.0)
    rate = result.info.particle_steps_done / result.info.wall_time
    return {"columns": columns, "N": particles, "precision": precision, "law": law, "wall_s": result.info.wall_time,
            "particle_steps": result.info.particle_steps_done, "particle_steps_per_s": rate, "launches": result.info.launches}


def small_sweep(taps: int, precision: str, *, device: str = "cuda:0") -> dict:
    """The bifurcation preset's shape: 600 amplitudes, N = 20, 10 Hz taps with t_r = 0.4 s, one
    Poincaré phase; ``taps`` taps (the full diagram has 100)."""
    scene = colsim.Scene.from_dict({
        "column": {"particles": 20},
        "contact": {"law": "walton_braun", "k1": 2.8e5, "restitution": 0.9},
        "floor": {"motion": "taps", "frequency": 10.0, "relaxation": 0.4, "taps": taps},
        "run": {"duration": taps * 0.45, "precision": precision},
        "record": {"interval": 1e-3, "series": [], "summary": ["max_overlap"], "poincare": [0.0]},
        "sweep": {"floor.amplitude": {"from": 0.05, "to": 3.0, "num": 600}},
    })
    colsim.simulate(scene.with_value("run.duration", 0.01), device=device)
    result = colsim.simulate(scene, device=device, chunk_seconds=10.0)
    return {"columns": 600, "taps": taps, "precision": precision, "wall_s": result.info.wall_time,
            "particle_steps_per_s": result.info.particle_steps_done / result.info.wall_time,
            "time_to_solution_100_taps_s": result.info.wall_time * 100 / taps}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", default="/tmp/out")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--compare", help="folder of a GPU visit's files: compare them with CPU runs here")
    parser.add_argument("--json", help="with --compare: write the comparison as JSON")
    args = parser.parse_args()
    wp.init()
    if args.compare:
        folder = Path(args.compare)
        print(f"{'scene':32s} {'first 0.1 s':>12s} {'whole run':>10s} {'summaries':>10s} {'> 1e-9 from [s]':>16s}")
        rows = {}
        for i, (path, duration) in enumerate(SCENES):
            saved = np.load(folder / "gpu_scenes.npz")
            gpu = {key.split(":", 1)[1]: saved[key] for key in saved.files if key.startswith(f"{i}:")}
            cpu = run_scene(path, duration, "cpu")
            gpu.setdefault("time", cpu["time"])
            rows[path] = row = compare(cpu, gpu)
            print(f"{path:32s} {row['series_max_rel_diff_window']:12.3e} {row['series_max_rel_diff']:10.3e} {row['summary_max_rel_diff']:10.3e} "
                  f"{row['first_time_above_tolerance']:16.4g}")
        if args.json:
            Path(args.json).write_text(json.dumps({"cards": ["cpu", str(json.loads((folder / 'gpu_visit.json').read_text()).get('card', '?'))],
                                                   "precision": "float64", "scenes": rows}, indent=1) + "\n", encoding="utf-8")
        return
    card = wp.get_device("cuda:0").name
    rows = {"card": card, "date": time.strftime("%Y-%m-%d %H:%M:%S"), "warp": wp.__version__, "throughput": []}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    arrays = {}
    for i, (path, duration) in enumerate(SCENES):
        arrays.update({f"{i}:{key}": value for key, value in run_scene(path, duration, "cuda:0").items()})
        print("ran", path, flush=True)
    np.savez_compressed(out / "gpu_scenes.npz", **arrays)
    for precision in ("float32", "float64"):
        for columns in ((2**14,) if args.quick else (2**14, 2**17)):
            rows["throughput"].append(throughput(columns, precision))
            print(rows["throughput"][-1], flush=True)
    rows["small_sweep"] = [small_sweep(2, precision) for precision in ("float32", "float64")]
    for row in rows["small_sweep"]:
        print(row, flush=True)
    for law_file in ("bench/laws/walton_braun_branchfree.py",):
        for precision in ("float32", "float64"):
            rows["throughput"].append(throughput(2**17, precision, law_file=law_file))
            print(rows["throughput"][-1], flush=True)
    (out / "gpu_visit.json").write_text(json.dumps(rows, indent=2))
    print(f"\ncard: {card}")
    print(f"{'law':24s} {'prec':8s} {'columns':>8s} {'particle-steps/s':>18s}")
    for row in rows["throughput"]:
        print(f"{row['law']:24s} {row['precision']:8s} {row['columns']:8d} {row['particle_steps_per_s']:18.3e}")


if __name__ == "__main__":
    main()
