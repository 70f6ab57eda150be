"""Reading a results file written by ``colsim run`` (layout: docs/results-format.md): its layout
checked first (:mod:`colsim.io.schema`), then its arrays as :class:`ResultsFile`, series read on
demand; :func:`verify_results` checks its digests (docs/integrity.md).
"""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..errors import SceneError
from .format import FORMAT_VERSION, attr_value
from .integrity import IntegrityProblem
from .schema import open_checked, read_object

__all__ = ["ResultsFile", "read_results", "verify_results"]


@dataclass
class ResultsFile:
    """What a results file holds, read with h5py (series are read on demand by :meth:`series`).

    Attributes:
        path: the file.  attrs: the root attributes (provenance, status, timings).
        scene_given, scene_resolved: the scene's TOML as given and with every default filled in.
        columns: per-column parameters (every swept path, and ``dt`` [s]), shape (column,).
        time: sample times [s], shape (sample,).  series_names: the recorded series.
        summary: per-column summaries, shape (column,) (per-sphere ones (column, particle)).
        poincare: Poincaré samples, shape (column, tap, phase).
        units: SI unit of every column parameter, series and summary, by name.
        checkpoint: the attributes of ``/checkpoint`` (``sample_index``, ``time`` [s], …), empty
            when the file has none.
        members: members K of every sweep column.  The file stores an ensemble's arrays with a
            member axis, (column, member, …); read here they are flattened to runs, member fastest
            (run c·K + k), as in :class:`colsim.Result`.
    """

    path: Path
    attrs: dict[str, Any]
    scene_given: str
    scene_resolved: str
    columns: dict[str, np.ndarray]
    time: np.ndarray
    series_names: tuple[str, ...]
    summary: dict[str, np.ndarray]
    poincare: dict[str, np.ndarray]
    units: dict[str, str]
    checkpoint: dict[str, Any] = field(default_factory=dict)
    members: int = 1
    format_version: int = FORMAT_VERSION

    @property
    def scene_name(self) -> str:
        return str(self.attrs.get("scene_name", self.path.stem))

    @property
    def complete(self) -> bool:
        return bool(self.attrs.get("complete", False))

    @property
    def column_count(self) -> int:
        return len(self.columns["dt"])

    @property
    def stopped_at(self) -> float:
        """Time of the last sample written [s]."""
        return float(self.time[-1]) if len(self.time) else 0.0

    def scene_dict(self) -> dict[str, Any]:
        """The resolved scene as a dict (``colsim.Scene.from_dict`` rebuilds it)."""
        return tomllib.loads(self.scene_resolved)

    def series(self, name: str, columns: Sequence[int] | np.ndarray | None = None) -> np.ndarray:
        """Series ``name``, shape (column, sample), for all or the given columns (in that order)."""
        if name not in self.series_names:
            raise SceneError("series", name, f"a series this file holds: {', '.join(self.series_names) or 'none'}")
        with open_checked(self.path) as (f, layout):
            data = f["series"][name]
            try:
                if data.ndim == 3:  # (column, member, sample): read whole sweep columns, flatten to runs
                    runs = np.arange(data.shape[0] * data.shape[1]) if columns is None else np.asarray(columns, dtype=int)
                    unique, inverse = np.unique(runs // data.shape[1], return_inverse=True)
                    block = data[unique.tolist(), :, :]
                    return block[inverse, runs % data.shape[1], :]
                if columns is None:
                    return data[()]
                unique, inverse = np.unique(np.asarray(columns, dtype=int), return_inverse=True)
                return data[unique.tolist(), :][inverse]
            except (OSError, ValueError) as exc:
                raise SceneError("results file", str(self.path), f"a colsim results file, but /series/{name} cannot be read "
                                                                 f"({type(exc).__name__}: {' '.join(str(exc).split())[:160]})") from None


def read_results(path: str | Path) -> ResultsFile:
    """Open a results file written by ``colsim run``: its layout is checked first
    (:mod:`colsim.io.schema`); SceneError naming the file and the object when it is missing,
    damaged or not one."""
    path = Path(path)
    with open_checked(path) as (f, layout):
        units: dict[str, str] = {}
        groups: dict[str, dict[str, np.ndarray]] = {}
        members = int(attr_value(f.attrs.get("members", 1)))
        for group in ("columns", "summary", "poincare"):
            groups[group] = {}
            for name, data in f.get(group, {}).items():
                values = np.asarray(read_object(path, f"{group}/{name}", lambda: data.asstr()[()] if h5py.check_string_dtype(data.dtype) else data[()]))
                if members > 1:  # to runs, member fastest
                    values = np.repeat(values, members, axis=0) if group == "columns" else values.reshape(-1, *values.shape[2:])
                groups[group][name] = values
                units[name] = str(attr_value(data.attrs.get("units", "")))
        record = layout.record
        groups["summary"] = _ordered(groups["summary"], record.get("summary", ()))
        series = f["series"]
        names = tuple(name for name in layout.series)
        units.update({name: str(attr_value(series[name].attrs.get("units", ""))) for name in series})
        return ResultsFile(
            path=path, attrs=layout.attrs, scene_given=layout.given,
            scene_resolved=layout.resolved, columns=groups["columns"], time=read_object(path, "series/time", lambda: series["time"][()]),
            series_names=names,
            summary=groups["summary"], poincare=groups["poincare"], units=units,
            checkpoint={k: attr_value(v) for k, v in f["checkpoint"].attrs.items()} if "checkpoint" in f else {},
            members=members,
            format_version=layout.version,
        )


def verify_results(path: str | Path) -> str | None:
    """Check every digest of a results file (docs/integrity.md): None when all match, else what
    does not (SceneError when its layout is wrong)."""
    from .integrity import verify_file

    with open_checked(path) as (f, layout):
        if layout.version < 2:
            return f"format_version {layout.version} files carry no digests: nothing could be verified"
        try:
            verify_file(f)
        except IntegrityProblem as exc:
            return str(exc)
    return None


def _ordered(items: dict[str, Any], order: Sequence[str]) -> dict[str, Any]:
    """``items`` in the scene's order (HDF5 lists names alphabetically)."""
    rank = {name: i for i, name in enumerate(order)}
    return dict(sorted(items.items(), key=lambda item: (rank.get(item[0], len(rank)), item[0])))
