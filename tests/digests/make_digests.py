"""SHA-256 digests of what the engine computes, to prove a refactor changes no bit of a result.

Every case is run on the CPU in float32 and float64 — every example (``examples/*.toml`` and the
two example plugins), the built-in default scene, every reproduction preset at quick size, the
wave and drop studies, the lanes-vs-thread cases of ``tests/engine_cases.py`` on both
kernels and the one-thread kernel with every diagnostic recorded — each shrunk (short ``run.duration``, every swept axis cut to its first and last value)
so that the whole set runs in well under a minute once the kernels are compiled.  For each run the
digest file holds the SHA-256 of every series, summary, Poincaré array, the time axis and the
final state (dtype, shape and bytes), and, in float64, a few early samples of every series (the
``probe``) for machines whose CPU differs.

Digests are per machine: Warp compiles CPU kernels for the host's instruction set, so another
CPU model may round differently (FMA contraction).  ``tests/test_digests.py`` compares the
digests bitwise only when ``/proc/cpuinfo``'s model name matches the recorded one; elsewhere it
compares the float64 probes with a tolerance, inside the predictability horizon of these short
runs.

    python tests/digests/make_digests.py            # write tests/digests/digests.json
    python tests/digests/make_digests.py --check    # compare with it, print what differs
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE.parent))  # tests/: engine_cases

import colsim  # noqa: E402
from colsim.bench.cases import full_diagnostics  # noqa: E402
from colsim.machine import cpu_model as machine_cpu_model  # noqa: E402
from colsim.report.presets import PRESETS, load_preset, planned_runs  # noqa: E402
from colsim.scene.shorttime import DROP_SCENE, WAVE_SCENE, builtin_scene, drop_scene, wave_scene  # noqa: E402
from engine_cases import LANES_SCENES, NAN_LAW, PULL_LAW, tapped_nan, tapped_pulling  # noqa: E402

DIGESTS = HERE / "digests.json"
PRECISIONS = ("float32", "float64")
DURATION_MAX = 0.08
"""Longest simulated time of a case [s]: a tap or two, a few thousand steps per column."""
PROBE_FRACTION = 0.1
"""The float64 probe holds the first tenth of every series (at least 3 samples): early enough that
another CPU's rounding has not yet grown past the tolerance of the test."""
PROBE_COLUMNS = 4
"""Columns kept in a probe."""


def cpu_model() -> str:
    """The CPU model (:func:`colsim.machine.cpu_model`), with the Warp CPU compiler flags where
    bench/suite_other_codegen.sh sets them: code built another way rounds like another CPU."""
    flags = os.environ.get("COLSIM_WARP_CPU_FLAGS")
    return machine_cpu_model() if flags is None else f"{machine_cpu_model()} (Warp CPU flags {flags})"


def shrink(scene: colsim.Scene, duration: float = DURATION_MAX) -> colsim.Scene:
    """The scene cut to ``duration`` and to the first and last value of every swept axis."""
    scene = scene.with_value("run.duration", min(scene.run.duration, duration))
    if not any(len(values) > 2 for _, values in scene.sweep.axes):
        return scene
    data = scene.to_dict()
    for path, values in scene.sweep.axes:  # all at once: a zip sweep keeps axes of equal length
        data["sweep"][path] = [values[0], values[-1]] if len(values) > 2 else list(values)
    return colsim.Scene.from_dict(data, name=scene.name, source_text=scene.source_text)


def _plugin_scene(path: Path, law: str) -> colsim.Scene:
    colsim.load_plugin(path)
    return colsim.Scene.from_dict(dict(
        column={"particles": 5}, contact={"law": law},
        floor={"motion": "taps", "amplitude": 0.5, "frequency": 20.0, "relaxation": 0.02, "taps": 1},
        run={"duration": 0.05}, record={"series": ["mass_center", "kinetic_energy", "floor_force"], "summary": ["max_overlap", "collisions", "kinetic_energy_max"]}))


def cases() -> Iterator[tuple[str, Callable[[], colsim.Scene], dict]]:
    """``(name, scene factory, simulate keyword arguments)`` for every case, in a fixed order."""
    for path in sorted((ROOT / "examples").glob("*.toml")):
        yield f"example {path.name}", (lambda p=path: shrink(colsim.load_scene(p))), {}
    for path, law in ((ROOT / "examples" / "custom_law_spring_dashpot.py", "spring_dashpot"),
                      (ROOT / "examples" / "custom_law_damped_hertz.py", "damped_hertz")):
        yield f"example {path.name}", (lambda p=path, l=law: _plugin_scene(p, l)), {}
    yield "scene default", (lambda: shrink(builtin_scene("scenes/default.toml"))), {}
    for name in PRESETS:
        def preset(name=name) -> colsim.Scene:
            runs = planned_runs(name, load_preset(name, "quick"))
            return shrink(runs[0].scene)
        yield f"preset {name}", preset, {}
    yield "study wave", (lambda: shrink(wave_scene(builtin_scene(WAVE_SCENE)))), {}
    yield "study drop", (lambda: shrink(drop_scene(builtin_scene(DROP_SCENE)))), {}
    lanes = {name: (lambda s=s: colsim.Scene.from_dict(s)) for name, s in LANES_SCENES.items()}
    lanes["nonfinite law"] = lambda: (colsim.load_plugin(NAN_LAW), tapped_nan([0.3, 0.5, 0.9], [1.0, 5e-6, 2e-5]))[1]
    lanes["pulling law"] = lambda: (colsim.load_plugin(PULL_LAW), tapped_pulling([0.3, 0.5, 0.9], [1.0, 5e-6, 2e-5]))[1]
    for name, make in lanes.items():
        yield f"lanes-vs-thread {name} / thread", (lambda m=make: m().with_value("run.kernel", "thread")), {}
        yield f"lanes-vs-thread {name} / lanes", (lambda m=make: m().with_value("run.kernel", "lanes")), {"chunk_samples": 7}
    for name, options in DIAGNOSTIC_CASES.items():
        yield f"diagnostics {name}", (lambda o=options: every_diagnostic_scene(**o)), {}


DIAGNOSTIC_CASES = {
    "leapfrog, Walton–Braun, N = 20": {"integrator": "leapfrog", "law": "walton_braun", "mixed": False},
    "velocity Verlet, Hertz, N = 7 and 20": {"integrator": "velocity_verlet", "law": "hertz", "mixed": True},
}
"""The one-thread kernel with every series and summary (``colsim bench``'s all-diagnostics set,
spheres 1 and 7 recorded): the per-step bookkeeping (overlap maxima, collisions, floor-force and
momentum peaks, energy work, wave gates) that no example asks for all at once.  Added after the
engine step (digests.json's ``added_after_the_step``), recorded from 7718c8c's code."""


def every_diagnostic_scene(integrator: str, law: str, mixed: bool) -> colsim.Scene:
    """Two taps of three columns (a/d 0.1, 0.8, 1.5), every diagnostic recorded, 0.06 s."""
    series, summaries = full_diagnostics(True)
    sweep = {"floor.amplitude": [0.1, 0.8, 1.5]}
    if mixed:
        sweep["column.particles"] = [7, 20]
    return colsim.Scene.from_dict(dict(
        column={"particles": 20}, contact={"law": law},
        floor={"motion": "taps", "amplitude": 0.5, "frequency": 20.0, "relaxation": 0.02, "taps": 2},
        run={"duration": 0.06, "integrator": integrator, "threads": 1, "device": "cpu"},
        record={"series": list(series), "summary": list(summaries), "spheres": [1, 7]}, sweep=sweep))


def _sha(array) -> str:
    array = np.ascontiguousarray(np.asarray(array))
    h = hashlib.sha256(f"{array.dtype.str}{array.shape}".encode())
    h.update(array.tobytes())
    return h.hexdigest()


def arrays_of(result: colsim.Result) -> dict[str, np.ndarray]:
    """Every array of a result that the digests cover, by a flat name."""
    out = {"time": result.time}
    for part in ("series", "summary", "poincare"):
        for name, values in getattr(result, part).items():
            out[f"{part}.{name}"] = values
    state = result.final_state
    items = state.items() if hasattr(state, "items") else state.arrays().items()
    for name, values in items:
        out[f"final_state.{name}"] = values
    return out


def probe(result: colsim.Result) -> dict[str, list]:
    """The first tenth of every float64 series, for the first columns (NaN as None)."""
    samples = len(result.time)
    keep = max(3, int(samples * PROBE_FRACTION))
    return {name: [[None if not np.isfinite(v) else float(v) for v in row[:keep]] for row in values[:PROBE_COLUMNS]]
            for name, values in result.series.items()}


def run_case(make: Callable[[], colsim.Scene], kwargs: dict, precision: str) -> colsim.Result:
    return colsim.simulate(make().with_value("run.precision", precision), device="cpu", **kwargs)


def compute(selected: Callable[[str], bool] = lambda name: True, log=print, expected: dict | None = None) -> dict:
    """Run every (selected) case in both precisions; the digest record.  With ``expected``, each
    run is compared at once (so that a partial run says what it has checked)."""
    record = {"cpu_model": cpu_model(), "warp": __import__("warp").__version__, "numpy": np.__version__, "cases": {}}
    for name, make, kwargs in cases():
        if not selected(name):
            continue
        for precision in PRECISIONS:
            t0 = time.perf_counter()
            result = run_case(make, kwargs, precision)
            entry = {"kernel": result.info.kernel, "digests": {k: _sha(v) for k, v in arrays_of(result).items()}}
            if precision == "float64":
                entry["probe"] = probe(result)
            record["cases"][f"{name} [{precision}]"] = entry
            verdict = ""
            if expected is not None:
                key = f"{name} [{precision}]"
                diff = differences({"cases": {key: expected["cases"][key]}} if key in expected["cases"] else {"cases": {}}, {"cases": {key: entry}})
                verdict = "  bitwise equal" if not diff else "  DIFFERS: " + "; ".join(diff)
            log(f"{time.perf_counter() - t0:6.2f} s  {name} [{precision}]  kernel={result.info.kernel} columns={result.info.model.column_count} samples={len(result.time)}{verdict}")
    return record


def differences(expected: dict, got: dict) -> list[str]:
    """Case/array names whose digests differ (or are missing on either side)."""
    out = []
    for case in sorted(set(expected["cases"]) | set(got["cases"])):
        a, b = expected["cases"].get(case), got["cases"].get(case)
        if a is None or b is None:
            out.append(f"{case}: {'new' if a is None else 'missing'}")
            continue
        if a["kernel"] != b["kernel"]:
            out.append(f"{case}: kernel {a['kernel']} → {b['kernel']}")
        for key in sorted(set(a["digests"]) | set(b["digests"])):
            if a["digests"].get(key) != b["digests"].get(key):
                out.append(f"{case}: {key}")
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="compare with the committed digests instead of writing them")
    parser.add_argument("-k", default="", help="only cases whose name contains this")
    args = parser.parse_args()
    t0 = time.perf_counter()
    record = compute(lambda name: args.k in name, expected=json.loads(DIGESTS.read_text()) if args.check else None)
    print(f"{len(record['cases'])} runs in {time.perf_counter() - t0:.1f} s on {record['cpu_model']}")
    if args.check:
        expected = json.loads(DIGESTS.read_text())
        if not args.k:
            diff = differences(expected, record)
        else:
            diff = differences({**expected, "cases": {k: v for k, v in expected["cases"].items() if k in record["cases"]}}, record)
        print("\n".join(diff) if diff else "every digest matches")
        return 1 if diff else 0
    DIGESTS.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    print(f"wrote {DIGESTS.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
