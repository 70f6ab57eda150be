"""The short-time-scale experiments of dissertation chapter 3 as scenes: wave speeds and the drop test.

:func:`wave_scene` turns a scene into the wave experiment (§3.2): every (law, pulse strength) a
column of one zip sweep, so all of them run in the same kernel launches; :func:`drop_scene` into
the Falcon-type drop test (§3.3): columns of N = 1 … N_max, with and without gravity.  Both add
the device-side diagnostics the analyses read (:mod:`colsim.analysis.wave`,
:mod:`colsim.analysis.drop`) to the scene's ``record`` and refuse scenes whose set-up does not fit,
with a message naming the field.  The built-in steel-bead scenes are package data
(``colsim/scenes/wave.toml``, ``drop.toml``).
"""

from __future__ import annotations

import importlib.resources
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import SceneError
from ..contact.registry import registry
from .scene import Scene, load_scene

__all__ = ["WAVE_SCENE", "DROP_SCENE", "WAVE_SUMMARIES", "WAVE_SERIES", "DROP_SUMMARIES", "DROP_SERIES", "builtin_scene",
           "builtin_scene_path", "wave_scene", "drop_scene", "swept_values", "default_spheres"]

WAVE_SCENE = "scenes/wave.toml"
"""Built-in scene of ``colsim wave`` (package data of colsim)."""
DROP_SCENE = "scenes/drop.toml"
"""Built-in scene of ``colsim drop``."""

WAVE_SUMMARIES = ("arrival_time", "front_time", "pulse_velocity_peak", "pulse_velocity_peak_time", "pulse_force_peak", "pulse_force_peak_time",
                  "contact_force_peak", "contact_force_peak_time", "max_overlap", "overlap_flagged", "nonfinite", "force_negative")
"""Per-sphere arrivals, the leading pulse's peaks, every contact's peak force, and the flags the
wave analysis reports."""
WAVE_SERIES = ("floor_force", "sphere_position", "sphere_velocity", "sphere_force")
"""F_fl(t), and the height, velocity and resultant force of each sphere of ``record.spheres``
(``sphere_force_<k>`` ...): the force-vs-time figure draws the forces; the positions and
velocities come along because the kernel builds its sphere probes for all three series at once
(a probe for only some of them does not compile yet)."""
DROP_SUMMARIES = ("floor_force_max", "floor_force_max_time", "floor_contact_end", "restitution_effective", "contact_force_peak",
                  "contact_force_peak_time", "max_overlap", "overlap_flagged", "nonfinite", "force_negative")
"""F_fl^max, t_max, the end of the floor contact, e_eff (3.5), the peak force of every contact
along the chain (and its time), and the flags."""
DROP_SERIES = ("floor_force",)
"""F_fl(t) of every column (Figs. 3.6, 3.8)."""

_WAVE_AXES = ("contact.law", "floor.amplitude")
_DROP_AXES = ("column.particles", "gravity.g")


def builtin_scene_path(name: str) -> Path:
    """The file of a built-in scene (``WAVE_SCENE``, ``DROP_SCENE``)."""
    with importlib.resources.as_file(importlib.resources.files("colsim") / name) as path:
        return Path(path)


def builtin_scene(name: str) -> Scene:
    """A built-in scene (``WAVE_SCENE``, ``DROP_SCENE``)."""
    return load_scene(builtin_scene_path(name))


def swept_values(scene: Scene, path: str) -> list[Any]:
    """The values a scene sweeps ``path`` over, or its one value."""
    axes = dict(scene.sweep.axes)
    return list(axes[path]) if path in axes else [scene.value(path)]


def default_spheres(particles: int) -> tuple[int, ...]:
    """Spheres whose force ``colsim wave`` records by default: the lowest, mid-chain ⌊(N + 1)/2⌋
    (where the pulse amplitude is read) and the top one (1-based)."""
    return tuple(sorted({1, (particles + 1) // 2, particles}))


def wave_scene(scene: Scene, *, laws: Sequence[str] = (), strengths: Sequence[float] = (), extra_k1: Sequence[float] = (),
               spheres: Sequence[int] = ()) -> Scene:
    """The wave experiment on ``scene``'s chain: one column per (law, tap amplitude a/d).

    Args:
        scene: zero gravity, spheres touching, a tapped floor; may sweep ``contact.law`` and
            ``floor.amplitude`` (the defaults of ``laws`` and ``strengths``), nothing else.
        laws: contact laws to compare (default: the scene's).
        strengths: tap amplitudes a/d [-] (default: the scene's).
        extra_k1: more bilinear (``walton_braun``) variants with these loading stiffnesses K₁
            [N/m], e.g. the Hertz-equivalent K̂₁ of eq. (3.4).
        spheres: spheres (1-based) whose resultant force is recorded as ``sphere_force_<k>``
            (default: the scene's ``record.spheres``, else :func:`default_spheres`).
    """
    if scene.floor.motion != "taps":
        raise SceneError("floor.motion", scene.floor.motion, "'taps': the wave command drives the pulse with a floor tap")
    if scene.value("initial.state") != "touching":
        raise SceneError("initial.state", scene.value("initial.state"), "'touching': the pulse enters an unloaded chain of touching spheres (§3.2)")
    _only_axes(scene, _WAVE_AXES, "the wave command sweeps contact.law and floor.amplitude itself")
    if scene.gravity.g != 0:
        raise SceneError("gravity.g", scene.gravity.g, "0 for the wave command: all contact forces are zero before the tap (§3.2)")
    laws = list(dict.fromkeys(laws or swept_values(scene, "contact.law")))
    field = "--strength" if strengths else "floor.amplitude"
    strengths = list(strengths or swept_values(scene, "floor.amplitude"))
    for value in strengths:
        if not float(value) > 0:
            raise SceneError(field, value, "a tap amplitude a/d > 0: without one the floor sends no pulse")
    variants: list[tuple[str, float | None]] = [(law, None) for law in laws] + [("walton_braun", float(k)) for k in extra_k1]
    names = list(dict.fromkeys(law for law, _ in variants))
    data = scene.to_dict()
    data.pop("sweep", None)
    contact = data["contact"]
    own = {spec.name for name in names for spec in registry().get(name, path="--law").parameters}
    data["contact"] = {"law": names[0], **{k: v for k, v in contact.items() if k in own}}
    sweep: dict[str, Any] = {"contact.law": [law for law, _ in variants for _ in strengths],
                             "floor.amplitude": [float(a) for _ in variants for a in strengths], "mode": "zip"}
    if extra_k1:
        k1 = float(scene.contact.parameters.get("k1", registry().get("walton_braun").parameter("k1").default))
        sweep["contact.k1"] = [k if k is not None else k1 for _, k in variants for _ in strengths]
        data["contact"].setdefault("k1", k1)
    data["sweep"] = sweep
    particles = int(scene.value("column.particles"))
    chosen = sorted({int(k) for k in spheres}) if spheres else list(scene.record.spheres or default_spheres(particles))
    if chosen[0] < 1 or chosen[-1] > particles:
        raise SceneError("record.spheres", chosen, f"sphere indices from 1 to column.particles = {particles}")
    data["record"]["spheres"] = chosen
    return _with_record(Scene.from_dict(data, name=scene.name, source_text=scene.source_text), WAVE_SERIES, WAVE_SUMMARIES)


def drop_scene(scene: Scene, *, particles: Sequence[int] = (), gravity: Sequence[float] = ()) -> Scene:
    """The drop test on ``scene``'s spheres: one column per (g, N), gravity varying slowest.

    Args:
        scene: ``initial.state = "drop"``; may sweep ``column.particles`` and ``gravity.g`` (the
            defaults of ``particles`` and ``gravity``), nothing else.
        particles: column sizes N.
        gravity: values of g [m/s²] (0 allowed).
    """
    if scene.value("initial.state") != "drop":
        raise SceneError("initial.state", scene.value("initial.state"), "'drop': every sphere starts at initial.velocity, just touching (docs/physics.md §5)")
    _only_axes(scene, _DROP_AXES, "the drop command sweeps column.particles and gravity.g itself")
    particles = sorted(dict.fromkeys(int(n) for n in (particles or swept_values(scene, "column.particles"))))
    gravity = list(dict.fromkeys(float(g) for g in (gravity or swept_values(scene, "gravity.g"))))
    data = scene.to_dict()
    data["sweep"] = {"gravity.g": gravity, "column.particles": particles, "mode": "product"}
    return _with_record(Scene.from_dict(data, name=scene.name, source_text=scene.source_text), DROP_SERIES, DROP_SUMMARIES)


def _only_axes(scene: Scene, allowed: tuple[str, ...], why: str) -> None:
    for path in scene.sweep.paths:
        if path not in allowed:
            raise SceneError(f"sweep.{path!r}", "swept", f"{why}; remove this axis from the scene")


def _with_record(scene: Scene, series: tuple[str, ...], summaries: tuple[str, ...]) -> Scene:
    record = scene.to_dict()["record"]
    data = scene.to_dict()
    data["record"] = {**record, "series": list(dict.fromkeys((*record["series"], *series))),
                      "summary": list(dict.fromkeys((*record["summary"], *summaries)))}
    return Scene.from_dict(data, name=scene.name, source_text=scene.source_text)
