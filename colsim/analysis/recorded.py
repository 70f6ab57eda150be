"""A run's recorded data as the long-time analyses read it — from a :class:`colsim.Result` or a
results file alike — and the per-column quantities of chapters 4–6 computed from it.

:class:`Recorded` holds the sample times, the series (read from a file on first use), the
summaries, the Poincaré samples and the scene, for all or some of the run's columns; every
scene value is available per column (:meth:`Recorded.values`), swept or not.  The quantity
functions below return one value per column and say what they need when a run lacks it, so
``colsim analyse``, the plot kinds and the reproduction report compute each quantity the same
way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SceneError
from ..io.results_file import ResultsFile
from ..contact.registry import load_plugin
from ..engine.result import Result
from ..scene.scene import Scene
from .collisions import collision_frequency
from .dilation import dilation_maxima, flight_time
from .poincare import mass_center_std
from .stopping import stopping_time_criteria

__all__ = ["Recorded", "results_scene", "stopping_times", "collision_means", "maxima", "flight_times", "tap_energy", "tap_acceleration",
           "mass_center_spread", "MAXIMA", "COLLISION_MEANS"]

MAXIMA = {"mass_center_max": "(ȳ/d)_max", "height_max": "y^d_max", "scaled_energy_max": "𝒦_max"}
"""The chapter-5 maxima (Tables 5.1–5.2) by summary name → symbol; all dimensionless."""
COLLISION_MEANS = ("total/plateau", "Simpson", "trapezoid")
"""The three means of the collision frequency f̄_c (§4.5.1)."""


def results_scene(results: ResultsFile) -> Scene:
    """The resolved scene of a results file (loading the plugin files the run used)."""
    for path in results.attrs.get("plugins", []) or []:
        load_plugin(path)
    return Scene.from_dict(results.scene_dict(), name=results.scene_name)


@dataclass
class Recorded:
    """What a run recorded, for some of its columns.

    Attributes:
        scene: the scene that ran.  origin: where the data came from (for messages).
        columns: the run's column indices these rows are, shape (column,).
        time: sample times [s], shape (sample,).
        summary: per-column summaries by name, shape (column,).
        poincare: ``poincare_mass_center`` / ``poincare_dilation``, shape (column, tap, phase).
        series_names: the recorded series.  read: ``read(name)`` → that series for ``columns``,
        shape (column, sample).
    """

    scene: Scene
    origin: str
    columns: np.ndarray
    time: np.ndarray
    summary: dict[str, np.ndarray]
    poincare: dict[str, np.ndarray]
    series_names: tuple[str, ...]
    read: Callable[[str], np.ndarray] = field(repr=False)
    _cache: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    _values: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @classmethod
    def from_result(cls, result: Result, columns: Sequence[int] | None = None) -> "Recorded":
        index = np.arange(result.column_count) if columns is None else np.asarray(columns, int)
        return cls(scene=result.scene, origin=f"the run of {result.scene.name}", columns=index, time=result.time,
                   summary={k: np.asarray(v)[index] for k, v in result.summary.items()},
                   poincare={k: v[index] for k, v in result.poincare.items()}, series_names=tuple(result.series),
                   read=lambda name: result.series[name][index])

    @classmethod
    def from_file(cls, results: ResultsFile, columns: Sequence[int] | None = None) -> "Recorded":
        index = np.arange(results.column_count) if columns is None else np.asarray(columns, int)
        return cls(scene=results_scene(results), origin=str(results.path), columns=index, time=results.time,
                   summary={k: np.asarray(v)[index] for k, v in results.summary.items()},
                   poincare={k: v[index] for k, v in results.poincare.items()}, series_names=results.series_names,
                   read=lambda name: results.series(name, index))

    @property
    def column_count(self) -> int:
        return len(self.columns)

    def series(self, name: str) -> np.ndarray:
        """Series ``name``, shape (column, sample) (read once)."""
        if name not in self._cache:
            self._cache[name] = np.asarray(self.read(name), float)
        return self._cache[name]

    def require(self, what: str, *, series: Sequence[str] = (), poincare: bool = False) -> None:
        """SceneError naming what ``what`` needs and this run lacks (series, Poincaré samples)."""
        missing = [name for name in series if name not in self.series_names]
        if missing:
            wanted = list(dict.fromkeys([*self.series_names, *series]))
            listed = ", ".join(f'"{name}"' for name in wanted)
            raise SceneError(what, str(self.origin), f"a run that recorded the series {_and(series)}; this one lacks {_and(missing)} "
                                                     f"(it holds {', '.join(self.series_names) or 'no series'}): run the scene again with "
                                                     f"--set 'record.series=[{listed}]' (or add them to record.series in the scene file)")
        if poincare and "poincare_mass_center" not in self.poincare:
            raise SceneError(what, "Poincaré samples", f"samples {self.origin} holds: record them with record.poincare = [0.0, …]")

    def values(self, path: str) -> np.ndarray:
        """Every column's value of the scene field at ``path`` (swept or not), shape (column,)."""
        if path not in self._values:
            self._values[path] = np.asarray(self.scene.columns().values(path))[self.columns]
        return self._values[path]

    @property
    def swept(self) -> tuple[str, ...]:
        """The swept paths whose value differs between these columns, in the sweep's order."""
        return tuple(p for p in self.scene.sweep.paths if len(set(self.values(p).tolist())) > 1)

    def groups(self, exclude: Sequence[str]) -> list[tuple[str, np.ndarray]]:
        """(label, mask) of each combination of the swept values other than ``exclude``, in the
        order they first appear (one group labelled "" when nothing else is swept)."""
        others = [p for p in self.swept if p not in exclude]
        keys = list(zip(*(self.values(p).tolist() for p in others))) if others else [()] * self.column_count
        out = []
        for key in dict.fromkeys(keys):
            mask = np.array([k == key for k in keys])
            out.append((", ".join(f"{p} = {_text(v)}" for p, v in zip(others, key)), mask))
        return out

    def period(self) -> np.ndarray:
        """Tap period T = 1/(2f) + t_r of every column [s]."""
        return 1.0 / (2.0 * self.values("floor.frequency").astype(float)) + self.values("floor.relaxation").astype(float)


def _text(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def stopping_times(rec: Recorded) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per criterion (energy, plateau, combined): (t_s [s], usable), shape (column,) each
    (:func:`colsim.analysis.stopping_time_criteria`)."""
    rec.require("stopping time", series=("kinetic_energy", "collisions"))
    return stopping_time_criteria(rec.time, rec.series("kinetic_energy"), rec.series("collisions"))


def collision_means(rec: Recorded) -> dict[str, np.ndarray]:
    """f̄_c [1/s] by each of :data:`COLLISION_MEANS`, up to the device's collision plateau where
    it was recorded (else the series' own), shape (column,) each."""
    rec.require("collision frequency", series=("collisions",))
    freq = collision_frequency(rec.time, rec.series("collisions"), plateau_time=rec.summary.get("collision_plateau_time"))
    return dict(zip(COLLISION_MEANS, (freq.mean, freq.simpson, freq.trapezoid)))


def maxima(rec: Recorded) -> dict[str, np.ndarray]:
    """The maxima of :data:`MAXIMA` this run allows [-] ((ȳ/d)_max in units of d): from the
    device summaries where recorded, else from the series (mass_center, free_space, scaled_energy)."""
    d = rec.values("column.diameter").astype(float)
    source = {"mass_center_max": "mass_center", "height_max": "free_space", "scaled_energy_max": "scaled_energy"}
    wanted = [source[name] for name in MAXIMA if name not in rec.summary and source[name] in rec.series_names]
    from_series = dilation_maxima(rec.time, {name: rec.series(name) for name in wanted}, diameter=d,
                                  particle_count=rec.values("column.particles").astype(float), tap_start=float(rec.scene.floor.start))
    out = {}
    for name in MAXIMA:
        values = rec.summary.get(name, from_series.get(name))
        if values is not None:
            out[name] = np.asarray(values, float) / (d if name == "mass_center_max" else 1.0)
    if not out:
        raise SceneError("maxima", ", ".join(MAXIMA), f"summaries or the series mass_center, free_space, scaled_energy; {rec.origin} has none")
    return out


def flight_times(rec: Recorded) -> np.ndarray:
    """Time for ȳ to come back to its value at the first tap's start [s] (§6.3.1), shape (column,)."""
    rec.require("flight time", series=("mass_center",))
    return flight_time(rec.time, rec.series("mass_center"), tap_start=rec.values("floor.start").astype(float))


def tap_energy(rec: Recorded) -> np.ndarray:
    """(aω)²/(gd) of every column [-] (ω = 2πf, a = (a/d)·d)."""
    d = rec.values("column.diameter").astype(float)
    a = rec.values("floor.amplitude").astype(float) * d
    omega = 2 * np.pi * rec.values("floor.frequency").astype(float)
    return (a * omega) ** 2 / (rec.values("gravity.g").astype(float) * d)


def tap_acceleration(rec: Recorded) -> np.ndarray:
    """Γ = aω²/g of every column [-]: above 1 the floor throws the column."""
    a = rec.values("floor.amplitude").astype(float) * rec.values("column.diameter").astype(float)
    return a * (2 * np.pi * rec.values("floor.frequency").astype(float)) ** 2 / rec.values("gravity.g").astype(float)


def mass_center_spread(rec: Recorded) -> np.ndarray:
    """S_ȳ (6.1, corrected) of every column over its own taps [start, start + taps·T) [-]."""
    rec.require("S_ȳ", series=("mass_center",))
    start = rec.values("floor.start").astype(float)
    end = start + rec.values("floor.taps").astype(float) * rec.period()
    return mass_center_std(rec.time, rec.series("mass_center"), rec.values("column.diameter").astype(float), start=start, end=end)


def _and(names: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    names = list(names)
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"
