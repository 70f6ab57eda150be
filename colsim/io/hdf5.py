"""Results files: the HDF5 writer that observes a run (layout: docs/results-format.md; reading one:
:mod:`colsim.io.results_file`).

:class:`WriterHDF5` is an observer in the HOOMD sense: attached to :func:`colsim.simulate`, it
only reads.  ``start`` lays out the file (provenance, scene, per-column parameters, empty
resizable series); every ``chunk`` appends that chunk's samples; every few minutes of wall time
and at the end the writer adds a checkpoint of the full state and publishes the file
(:mod:`colsim.io.commit`): the results path only ever holds a complete file whose series reach
exactly its checkpoint, so a run killed at any moment loses only the work since that checkpoint
and ``colsim resume`` continues it.  ``finish`` adds the summaries and marks the file complete
or incomplete.  Series are indexed by sample, so a resumed run (``append=True`` with
``simulate(..., state=...)``) rewrites exactly the samples from its start on.

The file needs nothing but h5py to read; :func:`colsim.io.results_file.read_results` is a
convenience.  Strings are UTF-8, numbers float64, nothing is pickled.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import shutil
import time as _time
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..diagnostics import PARTICLE_SUMMARIES, SERIES, SUMMARIES, expand_series, series_base
from ..engine.ensemble import ESTIMATOR, SENSITIVE_FRACTION, by_member, statistics
from ..errors import SceneError
from ..engine.kernels.features import KernelFeatures
from ..engine.result import Result, RunInfo, unit_of
from ..scene.scene import Scene
from .checkpoint import RunFingerprint, write_checkpoint
from .commit import OutputLock, create_exclusive, publish_copy, publish_move, working_path
from .shards import drop_shard_checkpoints, write_shard_checkpoints
from .format import FORMAT, FORMAT_VERSION, attr_value, utc_now
from .integrity import IntegrityProblem, SeriesLedger, group_digest, scene_digest, segment_digest
from .toml_text import dumps

__all__ = ["WriterHDF5", "FORMAT", "FORMAT_VERSION", "CHECKPOINT_SECONDS"]

SAMPLE_CHUNK = 1024
"""Samples per HDF5 chunk along the time axis."""
COLUMN_CHUNK_BYTES = 256 * 2**10
"""Target size of one HDF5 chunk of a series [bytes]."""
CHUNK_CACHE_BYTES = 64 * 2**20
"""HDF5 chunk cache while writing: holds a row of chunks of a wide sweep, so appends do not
recompress chunks over and over."""
CHECKPOINT_SECONDS = 300.0
"""Default wall time between two checkpoints [s]: a kill loses at most five minutes, and a
checkpoint (a state copy, one copy of the file and two fsyncs: tens of ms for files of a few MB,
a few seconds per GB) costs under 1 % of that for files up to about half a GB."""
CUMULATIVE = ("wall_time", "compile_time", "launches", "steps", "particle_steps", "checkpoints", "checkpoint_time")
"""Root attributes that add up over the segments of a resumed run."""
_STRING = h5py.string_dtype()


class WriterHDF5:
    """Write a run to ``path`` as it goes, with checkpoints, crash-safely.

    The writer updates a working copy (``path`` + ``.work``) after every chunk and publishes it
    onto ``path`` with a checkpoint at the start, every ``checkpoint_seconds`` and at the end.

    Args:
        path: the results file; created (replaced) unless ``append``.
        attrs: extra root attributes (strings, numbers or lists of strings), e.g. the command.
        append: continue a file written by an earlier, interrupted run of the same scene; the
            run must start at or before the file's last sample (``simulate(..., state=...)``);
            samples from there on are dropped and written again.
        checkpoint_seconds: wall time between two checkpoints [s] (0: after every chunk).
    """

    def __init__(self, path: str | Path, *, attrs: Mapping[str, Any] | None = None, append: bool = False,
                 checkpoint_seconds: float = CHECKPOINT_SECONDS):
        self.path = Path(path)
        self.work = working_path(self.path)
        self.attrs = dict(attrs or {})
        self.append = append
        self.checkpoint_seconds = checkpoint_seconds
        self.file: h5py.File | None = None
        """The working copy, open between ``start`` and ``finish``."""
        self.samples_written = 0
        self.checkpoints = 0
        """Checkpoints written by this writer."""
        self.checkpoint_time = 0.0
        """Wall time this writer spent writing checkpoints and publishing the file [s]."""
        self._interval = 0.0
        self._before: dict[str, float] = {}
        self._published = 0.0
        self._features: KernelFeatures | None = None
        self._members = 1
        self._fingerprint: RunFingerprint | None = None
        self._lock = OutputLock(self.path)
        self._ledger: SeriesLedger | None = None
        self.published_index: int | None = None
        self._checkpoint_index: int | None = None
        """The sample index of the last checkpoint published onto ``path`` by this writer (None: none yet)."""

    # -- observer protocol ----------------------------------------------------------------------
    def start(self, info: RunInfo) -> None:
        scene = info.model.scene
        self._interval = info.model.interval
        self._members = scene.members
        self._features = info.model.features()
        self._fingerprint = RunFingerprint.of(info.model, self._features)
        self._lock.acquire()
        self._claim_working_copy()
        if self.append:
            with os.fdopen(create_exclusive(self.work), "wb") as target, open(self.path, "rb") as source:
                shutil.copyfileobj(source, target, 2**20)
            self.file = h5py.File(self.work, "r+", rdcc_nbytes=CHUNK_CACHE_BYTES)
            self._check_same_scene(scene)
            self._ledger = SeriesLedger(self.file)
            self._truncate(info.samples_done)
            self._before = {name: attr_value(self.file.attrs.get(name, 0)) for name in CUMULATIVE}
            resumed = (f"{utc_now()}: {self.attrs.get('command', 'resumed')} from t = {info.samples_done * self._interval:g} s "
                       f"(sample {info.samples_done}) on {info.device} ({info.card})")
            self.file.attrs["resumed"] = [*attr_value(self.file.attrs.get("resumed", [])), resumed]
        else:
            os.close(create_exclusive(self.work))
            self.file = h5py.File(self.work, "w", rdcc_nbytes=CHUNK_CACHE_BYTES)
            self._layout(info, scene)
            self._ledger = SeriesLedger(self.file)
            self.file.attrs["start_time"] = utc_now()
        self.file.attrs.update({"device": info.device, "card": info.card, "precision": info.precision, "status": "running", "complete": False,
                                "checkpoint_every": self.checkpoint_seconds})
        if self.append:
            self._published = _time.monotonic()
        else:
            self._publish(info)

    def chunk(self, info: RunInfo, begin: int, end: int, series: dict[str, np.ndarray]) -> None:
        self._write_samples(begin, end, series)
        if _time.monotonic() - self._published >= self.checkpoint_seconds:
            self._publish(info)

    def finish(self, result: Result) -> None:
        done = len(result.time)
        if done > self.samples_written:
            self._write_samples(self.samples_written, done, {k: v[:, self.samples_written:done] for k, v in result.series.items()})
        self._trim_to_ledger()
        members = self._members
        for name, data in result.summary.items():
            _replace(self.file.require_group("summary"), name, self._member_axis(data), units=unit_of(name),
                     doc=_doc(name, (SUMMARIES, PARTICLE_SUMMARIES)))
        for name, data in result.poincare.items():
            _replace(self.file.require_group("poincare"), name, self._member_axis(data), units=unit_of(name), doc=_POINCARE_DOCS[name],
                     phases=list(result.scene.record.poincare))
        if members > 1:
            _write_statistics(self.file.require_group("statistics"), result.summary, members)
        for name in ("summary", "poincare"):
            if name in self.file:
                self.file[name].attrs["sha256"] = group_digest(self.file[name])
        # the state stands past the samples recorded only when a second Ctrl-C cut a chunk's
        # bookkeeping short: the last checkpoint then stays, and a resume recomputes from it
        started = _time.perf_counter()
        self._checkpoint(result.info, consistent_only=True)
        self.checkpoint_time += _time.perf_counter() - started
        if result.complete:
            drop_shard_checkpoints(self.file)
        self.file.attrs.update({"status": "complete" if result.complete else "incomplete", "complete": bool(result.complete),
                                "end_time": utc_now(), **self._progress(result.info)})
        self.file.close()
        self.file = None
        publish_move(self.work, self.path)
        self.published_index = self._checkpoint_index
        self._lock.release()

    @property
    def interval(self) -> float:
        """The run's sample interval [s] (known once the run started)."""
        return self._interval

    # -- file handling --------------------------------------------------------------------------
    def close(self) -> None:
        """End a run that failed: drop the working copy; ``path`` keeps the last published file."""
        if self.file is not None:
            try:
                self.file.close()
            except Exception:  # a full disk: what is published stays; the working copy is dropped
                pass
            self.file = None
            self.work.unlink(missing_ok=True)
        self._lock.release()

    def __enter__(self) -> "WriterHDF5":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _member_axis(self, data: np.ndarray) -> np.ndarray:
        """Per-run data (run, …) as the file stores it: (column, member, …) for an ensemble."""
        return by_member(data, self._members) if self._members > 1 else np.asarray(data)

    def _claim_working_copy(self) -> None:
        """Refuse to write while another process writes this run: HDF5 locks the working copy
        while it is open (a leftover of a killed run is not locked, and is overwritten)."""
        try:
            h5py.File(self.work, "r").close()
        except FileNotFoundError:
            return
        except OSError as exc:
            if "lock" in str(exc):
                raise SceneError("results file", str(self.path),
                                 f"a file no other process is writing, but another colsim process is writing it ({self.work} is locked)") from None

    def _publish(self, info: RunInfo) -> None:
        """Checkpoint the state, flush the working copy and publish it onto ``path``."""
        started = _time.perf_counter()
        self._checkpoint(info, consistent_only=False)
        self.file.attrs.update(self._progress(info))
        self.file.flush()
        publish_copy(self.work, self.path)
        self.published_index = self._checkpoint_index
        self.checkpoint_time += _time.perf_counter() - started
        self._published = _time.monotonic()

    def _checkpoint(self, info: RunInfo, *, consistent_only: bool) -> None:
        sample_index, arrays = info.state()
        if sample_index != self.samples_written:
            if consistent_only:
                return
            raise ValueError(f"{self.path}: the state stands at sample {sample_index} but {self.samples_written} samples are written")
        write_checkpoint(self.file, sample_index, arrays, interval=self._interval, features=self._features, fingerprint=self._fingerprint,
                         segment_digests=self._ledger.digests_before(sample_index),
                         lyapunov=info.read_lyapunov() if info.read_lyapunov is not None else None)
        self._checkpoint_index = sample_index
        if info.read_shards is not None:  # a sharded run: the shards ahead of this checkpoint keep their work
            write_shard_checkpoints(self.file, sample_index, info.read_shards())
        self.checkpoints += 1

    def _progress(self, info: RunInfo) -> dict[str, Any]:
        """Root attributes saying how far the run has come (with the segments before a resume)."""
        now = {"wall_time": info.wall_time, "compile_time": info.compile_time, "launches": info.launches, "steps": info.steps_done,
               "particle_steps": info.particle_steps_done, "checkpoints": self.checkpoints, "checkpoint_time": self.checkpoint_time}
        return {"stopped_at": max(self.samples_written - 1, 0) * self._interval, "samples_written": self.samples_written,
                **{name: self._before.get(name, 0) + value for name, value in now.items()}}

    def _truncate(self, samples: int) -> None:
        """Drop the samples from ``samples`` on (a resume writes them again)."""
        group = self.file["series"]
        stored = group["time"].shape[0]
        if samples > stored:
            self.close()
            raise ValueError(f"{self.path}: samples {stored}…{samples - 1} are missing (a run must resume at or before the file's end)")
        for data in group.values():
            data.resize(data.shape[:-1] + (samples,))
        try:
            self._ledger.truncate(samples)
        except IntegrityProblem as exc:
            self.close()
            raise SceneError("results file", str(self.path), f"a resumable colsim results file, but {exc}") from None
        self.samples_written = samples

    def _trim_to_ledger(self) -> None:
        """Series end where their digests end: samples a second Ctrl-C left half recorded are
        dropped (a resume computes them again)."""
        covered = self._ledger.end
        group = self.file["series"]
        if group["time"].shape[0] != covered:
            for data in group.values():
                data.resize(data.shape[:-1] + (covered,))
        self.samples_written = covered

    def _layout(self, info: RunInfo, scene: Scene) -> None:
        model = info.model
        f = self.file
        f.attrs.update({
            "format": FORMAT, "format_version": FORMAT_VERSION, "colsim_version": _version("colsim"), "warp_version": _version("warp-lang"),
            "h5py_version": h5py.__version__, "scene_name": scene.name, "column_count": model.column_count, "members": scene.members,
            "particle_max": model.particle_max, "sample_count": model.sample_count, "interval": model.interval, "duration": model.duration,
            "laws": [law.name for law in model.laws], "law_sources": [law.source for law in model.laws], **self.attrs,
        })
        group = f.create_group("scene")
        group.attrs["name"] = scene.name
        resolved = scene.to_dict()
        group.create_dataset("given", data=scene.source_text, dtype=_STRING)
        group.create_dataset("resolved", data=dumps(resolved), dtype=_STRING)
        group.create_dataset("resolved_json", data=json.dumps(resolved), dtype=_STRING)
        columns = f.create_group("columns")
        members = scene.members
        for path, values in {**model.swept, "dt": model.dt}.items():
            values = values[::members]  # one value per sweep column: its members share it
            spec = scene.field_of(path) if path != "dt" else None
            if values.dtype == object:
                data = columns.create_dataset(path, data=[str(v) for v in values], dtype=_STRING)
            else:
                data = columns.create_dataset(path, data=values)
            data.attrs.update({"units": spec.unit if spec else "s", "doc": spec.doc if spec else "time step of the column"})
        group.attrs["sha256"] = scene_digest([group[name].asstr()[()] for name in ("given", "resolved", "resolved_json")],
                                             {name: columns[name][()] for name in columns}, f.attrs)
        series = f.create_group("series")
        time = series.create_dataset("time", shape=(0,), maxshape=(None,), dtype=float, chunks=(SAMPLE_CHUNK * 4,))
        time.attrs.update({"units": "s", "doc": "sample times"})
        column_chunk = max(1, min(model.column_count, COLUMN_CHUNK_BYTES // (8 * SAMPLE_CHUNK)))
        columns = model.column_count // members
        lead = (columns, members) if members > 1 else (columns,)
        chunk_lead = (max(1, min(columns, column_chunk // members)), members) if members > 1 else (column_chunk,)
        for name in expand_series(scene.record.series, scene.record.spheres):
            data = series.create_dataset(name, shape=(*lead, 0), maxshape=(*lead, None), dtype=float,
                                         chunks=(*chunk_lead, SAMPLE_CHUNK), compression="gzip", compression_opts=4, shuffle=True,
                                         fillvalue=np.nan)
            data.attrs.update({"units": unit_of(name), "doc": _doc(name, (SERIES,))})
        f.create_group("summary")

    def _check_same_scene(self, scene: Scene) -> None:
        """The file's scene is ``scene`` (the device may differ: a run may move to another)."""
        stored, given = tomllib.loads(_text(self.file["scene/resolved"])), tomllib.loads(dumps(scene.to_dict()))
        for data in (stored, given):
            data.get("run", {}).pop("device", None)
        if stored != given:
            self.close()
            raise SceneError("results file", str(self.path), "a file written by a run of the same scene (its /scene/resolved differs)")

    def _write_samples(self, begin: int, end: int, series: Mapping[str, np.ndarray]) -> None:
        group = self.file["series"]
        if end > group["time"].shape[0]:
            group["time"].resize((end,))
        time = np.arange(begin, end) * self._interval
        group["time"][begin:end] = time
        stored: dict[str, np.ndarray] = {}  # the values as the file holds them (a member axis where there are members)
        for name, values in series.items():
            data = group[name]
            if end > data.shape[-1]:
                data.resize((*data.shape[:-1], end))
            stored[name] = np.asarray(values).reshape(*data.shape[:-1], end - begin)
            data[..., begin:end] = stored[name]
        self._ledger.append(begin, end, segment_digest(time, stored))
        self.samples_written = max(self.samples_written, end)


_STATISTIC_DOCS = {
    "mean": "mean of the members with a finite value", "std": "standard deviation of those members (ddof = 1)",
    "sem": "standard error of the mean, std/sqrt(members)", "ci95_low": "lower end of the 95 % Student-t interval of the mean",
    "ci95_high": "upper end of the 95 % Student-t interval of the mean", "members": "members with a finite value",
    "sensitive": f"1 where the members spread by more than {SENSITIVE_FRACTION:g} of |mean| or only some have a value (a single draw of a chaotic column)",
}


def _write_statistics(group: h5py.Group, summary: Mapping[str, np.ndarray], members: int) -> None:
    """``/statistics/<name>/<statistic>``, one value per sweep column (colsim.engine.ensemble.statistics)."""
    group.attrs.update({"estimator": ESTIMATOR, "members": members, "sensitive_fraction": SENSITIVE_FRACTION})
    for name, values in summary.items():
        stat = statistics(values, members)
        if name in group:
            del group[name]
        sub = group.create_group(name)
        sub.attrs.update({"units": unit_of(name), "doc": _doc(name, (SUMMARIES, PARTICLE_SUMMARIES))})
        for key, doc in _STATISTIC_DOCS.items():
            unit = "-" if key in ("members", "sensitive") else unit_of(name)
            _replace(sub, key, getattr(stat, key), units=unit, doc=doc)


def _replace(group: h5py.Group, name: str, data: np.ndarray, **attrs: Any) -> None:
    if name in group:
        del group[name]
    group.create_dataset(name, data=np.asarray(data, dtype=float)).attrs.update(attrs)


_POINCARE_DOCS = {"poincare_mass_center": "ȳ/d at the Poincaré phases of every tap (§6.2)",
                  "poincare_dilation": "Δ = (y_N − y_1)/d at the Poincaré phases of every tap (§6.6)"}


def _doc(name: str, catalogs: tuple[Mapping[str, Any], ...]) -> str:
    for catalog in catalogs:
        if name in catalog:
            return catalog[name].doc
        if series_base(name) in catalog:
            base, _, k = name.rpartition("_")
            return f"sphere {k}: {catalog[base].doc}"
    return ""


def _text(dataset: h5py.Dataset) -> str:
    return dataset.asstr()[()]


def _version(distribution: str) -> str:
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"

