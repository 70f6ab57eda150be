"""``colsim wave``: how a pulse travels through chains of different contact laws (dissertation §3.2).

Zero gravity, spheres just touching, one floor tap.  Every (law, pulse strength) is a column of
one sweep, so everything runs in the same kernel launches; the per-sphere arrival times, the
leading pulse's peaks and every contact's peak force are computed on the device, and the
resultant force on a few chosen spheres (``--spheres``) is recorded for the force figure.  The
tables set each column's speed beside its law's theory (in its velocity and its force form) and
fit how the speed depends on the strength; ``-o`` keeps the arrival times and forces, ``--json``
the tables as data; three figures are written beside the results file.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np
from rich.text import Text

from ..scene.devices import DEVICE_HELP
from ..analysis.wave import EquivalentStiffness, WaveReport, equivalent_stiffness_report, wave_report
from ..errors import SceneError
from ..engine.model import build_model
from ..contact.registry import registry
from ..engine.result import Result
from ..scene.scene import Scene
from ..scene.shorttime import WAVE_SCENE, wave_scene
from ..ui.wave import render_equivalent_stiffness, render_wave_report
from .common import add_overwrite_option, add_scene_options, scene_from_args, write_plots
from .drop import parse_sizes
from .run import EXIT_INTERRUPTED
from .study import finish_study, run_study

__all__ = ["register", "wave", "short_run_warning", "WAVE_PLOTS"]

WAVE_PLOTS = ("wave-speed", "wave-strength", "wave-force")
"""Figures ``colsim wave`` writes beside its results file."""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "wave", help="wave speeds: every law × pulse strength in one run, against each law's theory",
        description="Send a floor tap into a chain of touching spheres without gravity, for several contact laws and tap amplitudes "
                    "at once (each a column of one sweep), and compare the measured wave speeds with each law's theory.")
    add_scene_options(parser, optional=True, default_name="wave")
    parser.add_argument("--law", action="append", default=[], metavar="LAW", help="a contact law to compare (repeatable; default: the scene's)")
    parser.add_argument("--strength", action="append", default=[], type=float, metavar="A/D",
                        help="a pulse strength: tap amplitude a/d (repeatable; default: the scene's)")
    parser.add_argument("--equivalent-k1", type=float, metavar="ALPHA",
                        help="also run a bilinear chain with eq. (3.4)'s Hertz-equivalent K̂₁ = K_H√α, the secant of Hertz's force curve at the "
                             "overlap α = ALPHA·d, i.e. K̂₁ = K_H√(ALPHA·d) (e.g. ALPHA = 0.001), and report the speed it implies "
                             "(docs/physics.md §2)")
    parser.add_argument("--spheres", metavar="LIST",
                        help="spheres (1-based) whose resultant force is recorded for the wave-force figure, e.g. 1,20,40 or 1..5 "
                             "(default: the scene's record.spheres, else 1, N/2 and N)")
    parser.add_argument("-o", "--output", metavar="OUT.h5", help="results file (default: <scene name>.h5); figures go beside it")
    add_overwrite_option(parser)
    parser.add_argument("--json", metavar="FILE", help="also write the tables as JSON: one record per column, the fits per law")
    parser.add_argument("--device", metavar="DEVICE", help=f"{DEVICE_HELP}; overrides run.device")
    parser.add_argument("--no-plots", action="store_true", help="do not write the figures")
    parser.add_argument("-q", "--quiet", action="store_true", help="print only errors and the output paths")
    parser.set_defaults(func=wave)


def wave(args: argparse.Namespace) -> int:
    scene, origin = scene_from_args(args, default=WAVE_SCENE, laws=args.law)
    if args.device is not None:
        scene = replace(scene, run=replace(scene.run, device=args.device))
    plain = wave_scene(scene, laws=args.law, strengths=args.strength)
    particles = int(plain.value("column.particles"))
    if particles < 4:
        raise SceneError("column.particles", particles, "at least 4 spheres: the speeds are measured over the middle half")
    spheres = _spheres(args.spheres, particles) if args.spheres else ()
    equivalent = _equivalent(plain, args.equivalent_k1) if args.equivalent_k1 is not None else None
    scene = wave_scene(scene, laws=args.law, strengths=args.strength, extra_k1=(equivalent.k1,) if equivalent else (), spheres=spheres)
    run = run_study(args, scene, origin, _header(scene, origin), "wave")
    if run is None:
        return EXIT_INTERRUPTED
    report = wave_report(run.result.info.model, run.result.summary)
    if (warning := short_run_warning(report, scene.run.duration)) is not None:
        print(f"colsim wave: {warning}", file=sys.stderr)
    plots = [] if args.no_plots else write_plots(run.output, WAVE_PLOTS)
    measured = _equivalent_speed(run.result, report, equivalent)
    data = {**report.to_json(),
            "equivalent_stiffness": None if equivalent is None else {**equivalent.__dict__, "measured_speed": measured}}
    tables: list[object] = [render_wave_report(report), Text("")]
    if equivalent is not None:
        tables.extend((render_equivalent_stiffness(equivalent, measured), Text("")))
    return finish_study(args, run, data, plots, tables)


def short_run_warning(report: WaveReport, duration: float) -> str | None:
    """What to say when the main front did not reach the top sphere of every column within the
    run (None when it did): how far it got, what that leaves of the speeds, and a run.duration that
    would cover the chain at the pace the front kept."""
    late = [c for c in report.columns if not c.arrived]
    if not late:
        return None
    lo, hi = min(c.reached for c in late), max(c.reached for c in late)
    got = f"as far as sphere {lo}" if lo == hi else f"as far as spheres {lo} to {hi}"
    if hi == 0:
        got = "to no sphere"
    text = (f"the main front did not reach the top sphere in {len(late)} of {len(report.columns)} columns within run.duration = {duration:g} s "
            f"(it got {got} of {late[0].particles}); their column speeds (‡) use only the spheres it reached in the middle half, "
            "and are nan where fewer than two.")
    needed = report.duration_needed()
    if needed is not None:
        text += f" At the pace it kept, --set run.duration={float(f'{needed:.2g}'):g} covers the chain."
    return text


def _spheres(text: str, particles: int) -> list[int]:
    """``--spheres``: sphere indices from 1 to N."""
    spheres = parse_sizes(text, option="--spheres", what=f"sphere indices from 1 to N = {particles}")
    if max(spheres) > particles:
        raise SceneError("--spheres", text, f"sphere indices from 1 to N = {particles}")
    return spheres


def _equivalent(scene: Scene, fraction: float) -> EquivalentStiffness:
    """Eq. (3.4) for the scene's spheres and Hertz parameters (the scene's, else the law's defaults)."""
    if not 0.0 < fraction <= 0.1:
        raise SceneError("--equivalent-k1", fraction, "a fraction α of the diameter in (0, 0.1], e.g. 0.001")
    model = build_model(scene)
    hertz = registry().get("hertz", path="--equivalent-k1")
    values = {name: float(scene.contact.parameters.get(name, hertz.parameter(name).default)) for name in ("youngs_modulus", "poisson_ratio")}
    return equivalent_stiffness_report(fraction, values["youngs_modulus"], values["poisson_ratio"], float(model.diameter[0]), float(model.mass[0]))


def _equivalent_speed(result: Result, report: WaveReport, equivalent: EquivalentStiffness | None) -> float | None:
    """Mean column speed of the bilinear columns that use K̂₁ (None without the option)."""
    if equivalent is None:
        return None
    k1 = result.columns["contact.k1"]
    speeds = [c.speed.slope for c in report.columns if c.law == "walton_braun" and k1[c.column] == equivalent.k1]
    return float(np.mean(speeds))


def _header(scene: Scene, origin: str) -> str:
    strengths = sorted(set(dict(scene.sweep.axes)["floor.amplitude"]))
    variants = scene.column_count // len(strengths)
    return (f"colsim wave: {origin}\n  {scene.column_count} columns ({variants} law variants × {len(strengths)} tap amplitudes a/d = "
            f"{', '.join(f'{a:g}' for a in strengths)}), N = {scene.value('column.particles')}, g = 0, {scene.run.duration:g} s simulated; "
            f"force series of spheres {', '.join(str(k) for k in scene.record.spheres)}")
