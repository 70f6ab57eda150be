"""Every shape of work on one GPU visit (issue 17): the card's own ceilings, the 2¹⁷-column sweep,
velocity Verlet vs leap-frog with the kernels' register and local-memory use, all diagnostics vs
none, and long columns on the one-thread and chain kernels (bitwise compared on the card).

    python bench/gpu_shapes.py --out DIR [--quick]      (on the CUDA machine; writes DIR/gpu_shapes.json)

Every case is a ``colsim bench`` case (:func:`colsim.bench.cases.bench_scene`: N spheres under one
half-sine tap, a/d spread over the columns) with ``run.kernel`` set; its duration is sized from a
short warm-up run to about ``--target`` seconds of stepping.  A short table is printed last.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import warp as wp

import colsim
from colsim.bench.cases import BenchCase, bench_scene, DURATION_NOMINAL
from colsim.engine.kernels import chain
from colsim.machine import machine_info

ROOT = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------- the card's own ceilings
def make_fma(real):
    """An FMA-throughput kernel in precision ``real`` (wp.float32 or wp.float64): eight independent
    chains a ← a·b + c per thread, ``iterations`` steps each (16 FLOP per step)."""

    def fma(out: wp.array(dtype=real), iterations: int):
        i = wp.tid()
        b = real(0.999999)
        c = real(1.0e-7)
        a0 = real(i) * real(1.0e-9)
        a1 = a0 + real(1.0)
        a2 = a0 + real(2.0)
        a3 = a0 + real(3.0)
        a4 = a0 + real(4.0)
        a5 = a0 + real(5.0)
        a6 = a0 + real(6.0)
        a7 = a0 + real(7.0)
        for _k in range(iterations):
            a0 = a0 * b + c
            a1 = a1 * b + c
            a2 = a2 * b + c
            a3 = a3 * b + c
            a4 = a4 * b + c
            a5 = a5 * b + c
            a6 = a6 * b + c
            a7 = a7 * b + c
        out[i] = a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7

    return wp.kernel(fma, module="unique")


fma_f32 = make_fma(wp.float32)
fma_f64 = make_fma(wp.float64)


@wp.kernel
def copy_vec4(src: wp.array(dtype=wp.vec4), dst: wp.array(dtype=wp.vec4)):
    i = wp.tid()
    dst[i] = src[i]


def _timed(fn, repeats: int = 5) -> float:
    fn()
    wp.synchronize()
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        wp.synchronize()
        best = min(best, time.perf_counter() - t0)
    return best


def ceilings(device: str) -> dict:
    """FMA throughput [FLOP/s] in float32 and float64 and copy bandwidth [B/s], measured here."""
    card = wp.get_device(device)
    threads = card.sm_count * 2048 * 4
    out = {}
    for name, kernel, dtype, iterations in (("fma_float32", fma_f32, wp.float32, 8192), ("fma_float64", fma_f64, wp.float64, 2048)):
        buffer = wp.zeros(threads, dtype=dtype, device=device)
        seconds = _timed(lambda: wp.launch(kernel, dim=threads, inputs=[buffer, iterations], device=device))
        out[name] = 2.0 * 8 * iterations * threads / seconds
    count = 2**26  # 1 GiB of vec4
    src = wp.zeros(count, dtype=wp.vec4, device=device)
    dst = wp.zeros(count, dtype=wp.vec4, device=device)
    seconds = _timed(lambda: wp.launch(copy_vec4, dim=count, inputs=[src, dst], device=device))
    out["copy_bytes_per_s"] = 2.0 * count * 16 / seconds
    del src, dst
    return out


# ---------------------------------------------------------------- register / local memory use
def kernel_resources(kernel, device: str, block_dim: int | None) -> dict:
    """Registers per thread, local (spill) bytes per thread and static shared bytes of a loaded kernel."""
    try:
        module = kernel.module
        dev = wp.get_device(device)
        execs = [e for (ctx, bd), e in module.execs.items() if ctx == dev.context and (block_dim is None or bd == block_dim)]
        if not execs:
            execs = [e for (ctx, _), e in module.execs.items() if ctx == dev.context]
        function = execs[0].get_kernel_hooks(kernel).forward
        cuda = ctypes.CDLL("libcuda.so.1")
        value = ctypes.c_int()
        got = {}
        for key, attribute in (("registers", 4), ("local_bytes", 3), ("shared_bytes", 1), ("max_threads", 0)):
            cuda.cuFuncGetAttribute(ctypes.byref(value), attribute, ctypes.c_void_p(function))
            got[key] = value.value
        return got
    except Exception as error:  # a figure we could not read is reported as such, never guessed
        return {"error": repr(error)}


# ---------------------------------------------------------------- timing a case
def run_case(case: BenchCase, kernel: str, device: str, target: float, threads: int | None = None, reference=None) -> dict:
    """Warm up, size to ``target`` seconds, time once; compare the warm-up's final state bitwise with ``reference``."""
    chain.CHAIN_THREADS = threads or 256
    warm_duration = 2e-3

    def scene(duration):
        return bench_scene(case, duration=duration, device=device).with_value("run.kernel", kernel)

    warm = colsim.simulate(scene(warm_duration), device=device)
    rate_guess = warm.info.particle_steps_done / max(warm.info.wall_time, 1e-9)
    per_second = warm.info.particle_steps_done / warm_duration
    duration = min(DURATION_NOMINAL, max(warm_duration, round(target * rate_guess / per_second, 3)))
    if duration > 4 * warm_duration:  # size again from a longer run (launch costs dominate the warm-up)
        probe = colsim.simulate(scene(min(duration, 20 * warm_duration)), device=device)
        rate_guess = probe.info.particle_steps_done / max(probe.info.wall_time, 1e-9)
        duration = min(DURATION_NOMINAL, max(warm_duration, round(target * rate_guess / per_second, 3)))
    result = colsim.simulate(scene(duration), device=device)
    row = {"case": case.name, "columns": case.columns, "particles": case.particles, "precision": case.precision,
           "integrator": case.integrator, "diagnostics": case.diagnostics, "kernel_requested": kernel, "kernel": result.info.kernel,
           "chain_threads": chain.CHAIN_THREADS if result.info.kernel == "chain" else None,
           "chain_shape": list(chain.chain_shape(case.particles)) if result.info.kernel == "chain" else None,
           "simulated_time": duration, "particle_steps": result.info.particle_steps_done, "wall_time": result.info.wall_time,
           "rate": result.info.particle_steps_done / result.info.wall_time, "ns_per_particle_step": 1e9 * result.info.wall_time / result.info.particle_steps_done}
    if reference is not None:
        row["bitwise_vs_thread"] = all(np.array_equal(np.asarray(reference.final_state[k]), np.asarray(warm.final_state[k]), equal_nan=True)
                                       for k in reference.final_state) and \
            all(np.array_equal(reference.series[k], warm.series[k], equal_nan=True) for k in reference.series) and \
            all(np.array_equal(np.asarray(reference.summary[k]), np.asarray(warm.summary[k]), equal_nan=True) for k in reference.summary)
    row["_warm"] = warm
    return row


def resources_of(result, device: str) -> dict:
    """Register use of the kernel a result ran on (rebuilt from its features: the factory is cached)."""
    from colsim.engine.kernels.thread import make_chunk_kernel
    from colsim.engine.launch import choose_kernel
    model = result.info.model
    features = choose_kernel(model.features(), result.info.kernel, device, model.column_count)
    if features.kernel == "chain":
        block, per_thread = chain.chain_shape(features.particle_max)
        return kernel_resources(chain.make_chain_kernel(features, per_thread), device, block)
    if features.kernel == "thread":
        return kernel_resources(make_chunk_kernel(features), device, None)
    return {}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--target", type=float, default=1.0, help="stepping seconds per timed run")
    parser.add_argument("--quick", action="store_true", help="tiny sizes, to check the script")
    parser.add_argument("--device", default="cuda:0")
    parser.add_argument("--sections", nargs="*", default=["ceilings", "long", "sweep", "diagnostics", "wave"],
                        help="what to run (default: everything)")
    parser.add_argument("--sweep-columns", type=int, nargs="*", default=[2**17, 1024], help="column counts of the sweep section")
    parser.add_argument("--no-select", action="store_true", help="leave out the Walton–Braun-by-selection variant")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    device = args.device
    record = {"machine": machine_info(device), "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "rows": [], "ceilings": {}}
    out_file = args.out / "gpu_shapes.json"

    def save():
        rows = [{k: v for k, v in r.items() if not k.startswith("_")} for r in record["rows"]]
        out_file.write_text(json.dumps({**record, "rows": rows}, indent=1, default=str))

    def add(row):
        record["rows"].append(row)
        print(f"{row['case']:<46} {row['kernel']:<6} {row.get('chain_threads') or '':>5} {row['rate']:.3e}/s "
              f"{'bitwise' if row.get('bitwise_vs_thread') else ('DIFFERS' if row.get('bitwise_vs_thread') is False else '')}"
              f"{' FAILED: ' + row['error'] if 'error' in row else ''}", flush=True)
        save()
        return row

    def attempt(case: BenchCase, kernel: str, target: float, **options) -> dict:
        """:func:`run_case`'s row, or one with the error: a case the card refuses (a launch that
        needs more local memory than a thread has) must not lose the cases after it."""
        try:
            return add(run_case(case, kernel, device, target, **options))
        except Exception as error:
            return add({"case": case.name, "columns": case.columns, "particles": case.particles, "precision": case.precision,
                        "integrator": case.integrator, "kernel_requested": kernel, "kernel": kernel, "chain_threads": options.get("threads"),
                        "rate": float("nan"), "error": repr(error)[:800], "_warm": None})

    def resources(row: dict) -> dict:
        if row.get("_warm") is None:
            return {}
        try:
            return resources_of(row["_warm"], device)
        except Exception as error:
            return {"error": repr(error)}

    big = 2**10 if args.quick else 2**17
    t = args.target
    # 1. ceilings
    sections = set(args.sections)
    if wp.get_device(device).is_cuda and "ceilings" in sections:
        record["ceilings"] = ceilings(device)
        print("ceilings", record["ceilings"], flush=True)
        save()
    # 2. long columns: the thread kernel and the chain kernel at several widths, bitwise compared
    for columns, n, widths, precisions in () if "long" not in sections else ((20, 1000, (256, 1024, 128), ("float64", "float32")), (204, 100, (128, 32), ("float64", "float32")),
                                           (1, 10_000, (1024, 256), ("float64",)), (1, 100_000, (1024,), ("float64",))):
        if args.quick:  # (8 threads: 25 spheres each, the per-thread-array path a chain of 10^4 beads takes)
            columns, n, widths = min(columns, 4), min(n, 200), (*widths, 8)
        for precision in precisions:
            case = BenchCase("shape", columns, n, precision=precision)
            reference = None
            if n <= 10_000:
                reference = attempt(case, "thread", t if n < 10_000 else 0.3)["_warm"]
            for width in widths:
                attempt(case, "chain", t, threads=width, reference=reference)
            record["rows"][-1]["resources"] = resources(record["rows"][-1])
    # 3. the big sweep, leap-frog and velocity Verlet, with register use
    colsim.load_plugin(ROOT / "bench/laws/walton_braun_select.py")
    for columns in ([min(c, big) for c in args.sweep_columns] if "sweep" in sections else ()):
        for precision in ("float32", "float64"):
            for integrator in ("leapfrog", "velocity_verlet"):
                row = attempt(BenchCase("sweep", columns, 20, precision=precision, integrator=integrator), "thread", t)
                row["resources"] = resources(row)
                print("   resources", row["resources"], flush=True)
                if integrator == "leapfrog" and columns == big and not args.no_select:
                    # the Walton–Braun law by selection instead of branches: bitwise the same on this card?
                    select = attempt(BenchCase("sweep", columns, 20, law="walton_braun_select", precision=precision), "thread", t,
                                     reference=row["_warm"])
                    select["resources"] = resources(select)
    # 4. all diagnostics vs none at the same sample interval (canonical 1,024 × 20 and the big sweep)
    for columns in (big,) if "diagnostics" in sections else ():
        for diagnostics in ("none", "all"):
            attempt(BenchCase("diagnostics", columns, 20, diagnostics=diagnostics), "thread", t)
    save()
    # 5. the wave study on a chain of 10^4 beads: thread vs chain (auto), bitwise, then through the CLI
    from colsim.scene.shorttime import wave_scene
    n_wave = 200 if args.quick else 10_000
    wave = wave_scene(colsim.load_scene(ROOT / "colsim/scenes/wave.toml")).with_value("column.particles", n_wave)
    wave = wave.with_value("run.duration", 1.5e-3)
    runs = {}
    for kernel in ("thread", "auto") if "wave" in sections else ():
        chain.CHAIN_THREADS = 256
        try:
            colsim.simulate(wave.with_value("run.duration", 2e-5).with_value("run.kernel", kernel), device=device)  # compile
            result = colsim.simulate(wave.with_value("run.kernel", kernel), device=device)
        except Exception as error:
            add({"case": f"wave 8×{n_wave} (1.5 ms)", "kernel_requested": kernel, "kernel": kernel, "rate": float("nan"), "error": repr(error)[:800]})
            continue
        runs[kernel] = result
        row = {"case": f"wave 8×{n_wave} (1.5 ms)", "columns": 8, "particles": n_wave, "precision": "float64", "kernel_requested": kernel,
               "kernel": result.info.kernel, "chain_threads": 256 if result.info.kernel == "chain" else None,
               "particle_steps": result.info.particle_steps_done, "wall_time": result.info.wall_time,
               "rate": result.info.particle_steps_done / result.info.wall_time}
        if kernel == "auto" and "thread" in runs:
            a = runs["thread"]
            row["bitwise_vs_thread"] = all(np.array_equal(np.asarray(a.summary[k]), np.asarray(result.summary[k]), equal_nan=True) for k in a.summary) and \
                all(np.array_equal(a.series[k], result.series[k], equal_nan=True) for k in a.series)
        add(row)
    # 6. colsim wave on a chain of 10^4 beads (the use case), through the CLI
    record["wave_cli"] = {}
    if "wave" in sections:
        record["wave_cli"] = wave_cli(args.out, n_wave, device)
    save()
    table(record)


WAVE_PACE = 1.1 / 10_000
"""Simulated time [s] per bead that lets the slowest front of the built-in wave scene (bilinear,
94.66 m/s over 8 mm beads) reach the top sphere, with the margin ``colsim wave`` itself proposes."""


def wave_cli(out: Path, n_wave: int, device: str, timeout: float = 150.0) -> dict:
    """Time ``colsim wave --set column.particles=N`` end to end (compile, run, analysis, files),
    long enough for every front to reach the top sphere (one sample per 10 µs)."""
    duration = WAVE_PACE * n_wave
    command = [sys.executable, "-m", "colsim", "wave", "--set", f"column.particles={n_wave}", "--set", f"run.duration={duration:g}",
               "--set", "record.interval=1e-5", "--device", device, "--no-plots", "-q", "-o", str(out / "wave.h5"), "--json", str(out / "wave.json")]
    t0 = time.perf_counter()
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
        code, tail = done.returncode, done.stderr[-2000:]
    except subprocess.TimeoutExpired as exc:
        code, tail = None, f"timed out after {timeout:g} s; " + (exc.stderr or b"")[-1500:].decode(errors="replace")
    (out / "wave.h5").unlink(missing_ok=True)
    return {"particles": n_wave, "duration": duration, "seconds": time.perf_counter() - t0, "returncode": code, "stderr_tail": tail}


def table(record: dict) -> None:
    """The short table, printed last."""
    print(f"\ncard: {record['machine'].get('card')}")
    c = record["ceilings"]
    if c:
        print(f"ceilings: FMA f32 {c['fma_float32']:.3e} FLOP/s, f64 {c['fma_float64']:.3e} FLOP/s, copy {c['copy_bytes_per_s']:.3e} B/s")
    for row in record["rows"]:
        print(f"{row['case']:<46} {row['kernel']:<6} {str(row.get('chain_threads') or ''):>5} {row['rate']:10.3e}/s  "
              f"{row.get('bitwise_vs_thread', '')} {row.get('resources', '')}")
    if record["wave_cli"]:
        print("wave cli", record["wave_cli"]["seconds"], "s rc", record["wave_cli"]["returncode"])


if __name__ == "__main__":
    main()
