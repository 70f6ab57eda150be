"""A column set split into shards that advance side by side: one per CPU thread, or one per device.

Columns never interact, so each shard is an independent model, state and launcher, and the
shards' results are bitwise those of one launch over all columns.  On the CPU, Warp's launches run
on one thread but release the GIL, so launches on disjoint column slices from several Python
threads run in parallel; with several devices (``run.device = "cuda:all"``, ``"cuda:0,1"``,
``"cpu,cpu"``) there is one shard and one host thread per device, each advancing its shard with
:func:`advance_shard` (the function a Dask worker owning one device calls too) and copying its
chunk's samples to the host, where the chunk is gathered in column order.

How columns are split (:func:`split_columns`): shard *d* gets ``C·w_d / Σw`` columns (largest
remainder), interleaved over the sweep so that each gets a share of its cheap and dear columns —
with equal weights exactly every D-th column, as the CPU thread shards always had.  The weights
(:func:`device_weights`) are 1 each when the devices are of one kind (all CPU, or CUDA cards of one
name: ``cuda:0,cuda:0`` included); otherwise each device's speed is measured by a short calibration
launch on a copy of a few of the run's columns (:func:`measure_speeds`), which is then discarded:
the split decides only where a column runs, never what it computes.  A Lyapunov run
keeps each column with its shadow in one shard (``paired``) and gives stops at which every shard
pauses inside its chunk, in its own thread, to renormalise its pairs.
"""

from __future__ import annotations

import threading
import time as _time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import warp as wp

from .kernels.features import KernelFeatures
from .launch import ChunkLauncher
from ..machine import card_name, cpu_cores
from .model import Model
from .result import DeviceShare
from .state import HostState, State, join_arrays, split_arrays

__all__ = ["ColumnShards", "thread_count", "cpu_stack_bytes", "run_with_stack", "STACK_PLAIN", "share_counts", "split_columns", "advance_shard", "device_weights", "measure_speeds", "same_kind",
           "CALIBRATION_COLUMNS", "CALIBRATION_WORK"]

STACK_PLAIN = 4 << 20
"""Stack [bytes] a CPU shard may need and still run in a thread of the default size (Linux gives
the main thread and glibc every new thread 8 MiB); above it the shards run in threads started with
:func:`cpu_stack_bytes`."""
STACK_FIXED, STACK_PER_SPHERE, STACK_PER_HISTORY = 265_000, 84, 24
"""The one-thread kernel's stack frame on the CPU for a column longer than
:data:`~colsim.engine.kernels.features.UNROLL_PARTICLES_MAX` (state in per-thread arrays): about
265 kB plus 84 bytes per sphere, measured with ``objdump`` for the default scene's float64
Walton–Braun kernel at N = 2,000 and 100,000 (432,888 and 8,664,888 bytes), with up to three copies
of each further history value (8 bytes) assumed."""


def cpu_stack_bytes(features: KernelFeatures) -> int:
    """Stack [bytes] a CPU thread needs to run the kernel of ``features``: twice the one-thread
    kernel's estimated frame (:data:`STACK_FIXED` …) for a column of per-thread arrays, 0 for an
    unrolled one (its state is in registers) and for the tile kernels."""
    if features.unrolled or features.kernel != "thread":
        return 0
    per_sphere = STACK_PER_SPHERE + STACK_PER_HISTORY * max(0, features.history_size - 1)
    return 2 * (STACK_FIXED + features.particle_max * per_sphere)


CALIBRATION_COLUMNS = {"cpu": 256, "cuda": 65536}
"""Columns of the calibration launch, by device kind: enough to fill the device (a GPU needs tens of
thousands of threads to reach its throughput), never more than the run has."""
CALIBRATION_WORK = 2e7
"""Particle-steps (Σ N × steps) of one device's timed calibration launch: milliseconds on a GPU, a
fraction of a second on a CPU core."""


def thread_count(requested: int, device: str, columns: int, *, kernel: str = "thread") -> int:
    """Threads to use: ``requested`` (0 = every CPU core) on the CPU, one on a GPU and for the
    lanes kernel (Warp's CPU tile kernels keep their block-shared memory pointer in one
    process-wide variable on x86-64, so two of them must never run at once), and one per device
    for a run on several devices (``device`` a comma-separated list)."""
    if "," in device or not device.startswith("cpu") or kernel in ("lanes", "chain"):
        return 1
    cores = cpu_cores()
    return max(1, min(requested or cores, columns))


def share_counts(count: int, weights: Sequence[float]) -> list[int]:
    """How many of ``count`` columns each shard gets: ``count·w_d/Σw`` rounded by largest remainder
    (ties to the first shard).  Non-positive or non-finite weights count as equal ones."""
    w = np.asarray(weights, dtype=float)
    if w.size == 0:
        raise ValueError("share_counts: no shards")
    if not np.all(np.isfinite(w)) or np.any(w <= 0):
        w = np.ones_like(w)
    quota = count * w / w.sum()
    counts = np.floor(quota).astype(np.int64)
    left = int(count - counts.sum())
    counts[np.argsort(-(quota - counts), kind="stable")[:left]] += 1
    return [int(n) for n in counts]


def split_columns(count: int, weights: Sequence[float]) -> list[np.ndarray]:
    """Columns ``0 … count − 1`` in ``len(weights)`` shards of :func:`share_counts` columns each,
    every shard spread evenly over the column range (shard *d*'s *k*-th column sits near
    ``(k + ½)/n_d`` of the range), so equal weights give every D-th column."""
    counts = share_counts(count, weights)
    if len(counts) == 1:
        return [np.arange(count)]
    keys = np.concatenate([(np.arange(n) + 0.5) / n for n in counts if n] or [np.empty(0)])
    owners = np.concatenate([np.full(n, d) for d, n in enumerate(counts) if n] or [np.empty(0, np.int64)])
    owner = owners[np.lexsort((owners, keys))]  # column c goes to owner[c]
    return [np.flatnonzero(owner == d) for d in range(len(counts))]


def advance_shard(launcher: ChunkLauncher, state: State, end: int, buffer: wp.array,
                  out: np.ndarray | None = None, *, fetch: bool = True) -> tuple[float, np.ndarray | None]:
    """Advance one device's shard from ``state.sample_index`` to sample ``end`` in launches of at
    most the buffer's samples, wait for the device, and return the wall time [s] with the samples.

    With ``out`` (host, shape (series, shard column, end − begin)) each launch's samples are copied
    into it and ``out`` comes back; without, the advance must fit one launch and the samples come
    back as the host copy of the buffer (series, shard column, ≥ end − begin) — no second copy.
    None when the kernel records no series, or with ``fetch=False`` (the samples stay in ``buffer``
    for the caller to read once: a Lyapunov chunk advances in pieces between renormalisations).

    The one function that advances a shard: :class:`ColumnShards` calls it on each device's host
    thread (the device-to-host copy included), and a Dask worker owning one device calls it for a
    segment (:func:`colsim.cluster.job.run_segment`)."""
    started = _time.perf_counter()
    recording = bool(launcher.features.series)
    begin = state.sample_index
    capacity = int(buffer.shape[2]) if recording else max(end - begin, 1)  # without series the buffer is not written: one launch
    if out is None and end - begin > capacity:
        raise ValueError(f"advance_shard: {end - begin} samples do not fit one launch of {capacity}; give out=")
    host = None
    while state.sample_index < end:
        first = state.sample_index
        stop = min(end, first + capacity)
        launcher.advance(state, stop, buffer)
        if recording and (fetch or out is not None):
            host = buffer.numpy()  # waits for the launch
            if out is not None:
                out[:, :, first - begin: stop - begin] = host[:, :, : stop - first]
    wp.synchronize_device(launcher.device)  # CUDA launches are asynchronous: the shard is done when its device is
    return _time.perf_counter() - started, (out if out is not None else host) if recording and (fetch or out is not None) else None


def same_kind(devices: Sequence[str]) -> bool:
    """Whether the devices are of one kind (all CPU, or CUDA cards of one name): then an equal
    split of the columns is the proportional one."""
    if all(d.startswith("cpu") for d in devices):
        return True
    if not all(d.startswith("cuda") for d in devices):
        return False
    return len({str(wp.get_device(d).name) for d in devices}) == 1


def device_weights(model: Model, features: KernelFeatures, devices: Sequence[str], arrays: HostState, sample_index: int, *,
                   calibrate: bool | None = None) -> list[float]:
    """Each device's weight in the split: 1 each for devices of one kind (:func:`same_kind`),
    else (or with ``calibrate``) their measured speeds (:func:`measure_speeds`)."""
    if len(devices) < 2 or (calibrate is None and same_kind(devices)) or calibrate is False:
        return [1.0] * len(devices)
    return measure_speeds(model, features, devices, arrays, sample_index)


def measure_speeds(model: Model, features: KernelFeatures, devices: Sequence[str], arrays: HostState, sample_index: int) -> list[float]:
    """Σ N × steps per second of each device entry, from a timed launch of a few of the run's
    columns (:data:`CALIBRATION_COLUMNS`, :data:`CALIBRATION_WORK`) from a copy of their state at
    ``sample_index``, after one untimed launch (kernel load, first touch).  A card named k times
    in ``devices`` gets 1/k of its speed per entry.  Nothing of the run's state changes."""
    remaining = model.sample_count - 1 - sample_index
    if remaining < 1:
        return [1.0] * len(devices)
    speed: dict[str, float] = {}
    for device in dict.fromkeys(devices):
        kind = "cpu" if device.startswith("cpu") else "cuda"
        count = min(model.column_count, CALIBRATION_COLUMNS[kind])
        columns = np.unique(np.linspace(0, model.column_count - 1, count).astype(np.int64))
        subset = model.select(columns)
        part = split_arrays(arrays, features, columns)
        work = float(np.sum(subset.particle_count.astype(float) * subset.steps_per_sample))
        samples = int(min(remaining, max(1, CALIBRATION_WORK // max(work, 1.0))))
        launcher = ChunkLauncher(subset, features, device)
        launcher.load()
        buffer = launcher.series_buffer(samples)
        advance_shard(launcher, State.from_arrays(sample_index, part, features, device), sample_index + 1, buffer)
        seconds, _ = advance_shard(launcher, State.from_arrays(sample_index, part, features, device), sample_index + samples, buffer)
        speed[device] = work * samples / max(seconds, 1e-9)
    repeats = {device: list(devices).count(device) for device in speed}
    return [speed[device] / repeats[device] for device in devices]


class ColumnShards:
    """Every column of a model, in shards that advance together chunk by chunk.

    Args:
        model: the whole column set.  features: its kernel variant (shared by all shards).
        device: a Warp device, or several (one shard each).  arrays: the whole state as host
        arrays (see :class:`State`).  sample_index: the sample the state stands at.
        threads: shards to make on one CPU device.  weights: the devices' relative speeds
        (:func:`device_weights`; default equal).  paired: a Lyapunov run's column count C: the
        columns 0 … C − 1 are split and each shard also takes the same columns' shadows (+ C), so
        that it renormalises its own pairs.
    """

    def __init__(self, model: Model, features: KernelFeatures, device: str | Sequence[str], arrays: HostState, sample_index: int,
                 threads: int, *, weights: Sequence[float] | None = None, paired: int | None = None):
        self.features = features
        self.count = model.column_count
        devices = (device,) if isinstance(device, str) else tuple(device)
        self._per_device = len(devices) > 1  # shards of several devices (reported in RunInfo.devices), not one device's threads
        if len(devices) == 1 and threads > 1:
            devices, weights = devices * threads, None
        weights = [1.0] * len(devices) if weights is None else list(weights)
        if len(weights) != len(devices):
            raise ValueError(f"ColumnShards: {len(weights)} weights for {len(devices)} devices")
        primary = model.column_count if paired is None else paired
        columns = split_columns(primary, weights) if len(devices) > 1 else [np.arange(primary)]
        if paired is not None:  # each shard also advances its columns' shadows
            columns = [np.concatenate([cols, cols + paired]) for cols in columns]
        kept = [k for k, cols in enumerate(columns) if len(cols)] or [0]  # fewer columns than devices: the idle ones drop out
        self.devices = [devices[k] for k in kept]
        self.columns = [columns[k] for k in kept]
        self.weights = [float(weights[k]) for k in kept]
        single = len(self.columns) == 1
        self.launchers = [ChunkLauncher(model if single else model.select(cols), features, dev) for cols, dev in zip(self.columns, self.devices)]
        self.states = [State.from_arrays(sample_index, arrays if single else split_arrays(arrays, features, cols), features, dev)
                       for cols, dev in zip(self.columns, self.devices)]
        # Warp's CPU tile kernels (lanes, chain) must never run two at once (see thread_count): their CPU shards take turns
        on_cpu = any(dev.startswith("cpu") for dev in self.devices)
        serial = features.kernel in ("lanes", "chain") and on_cpu
        # a long column's per-thread arrays can outgrow a default thread's stack (N ≈ 10⁵ needs ~9 MB)
        stack = cpu_stack_bytes(features) if on_cpu else 0
        self._stack = stack if stack > STACK_PLAIN else 0
        self._pool = None if single or serial or self._stack else ThreadPoolExecutor(len(self.columns), thread_name_prefix="colsim-shard")
        self._buffers: list = []
        self._work = [float(np.sum(launcher.model.particle_count.astype(float) * launcher.model.steps_per_sample)) for launcher in self.launchers]
        self._sample_count = model.sample_count
        self._seconds = [0.0] * len(self.columns)
        self._particle_steps = [0.0] * len(self.columns)
        cards = {dev: card_name(dev) for dev in dict.fromkeys(self.devices)}
        self._cards = [cards[dev] for dev in self.devices]

    @property
    def sample_index(self) -> int:
        return self.states[0].sample_index

    @property
    def launches(self) -> int:
        return sum(launcher.launches for launcher in self.launchers)

    def load(self) -> None:
        """Compile or fetch the kernel (shared by every shard) and load it on each device."""
        loaded = set()
        for launcher in self.launchers:
            if launcher.device not in loaded:
                launcher.load()
                loaded.add(launcher.device)

    def advance(self, end: int, samples_max: int, stops: Sequence[int] = (),
                between: Callable[[int, State], None] | None = None) -> np.ndarray | None:
        """Advance every shard to sample ``end``; the chunk's series, shape (series, column, sample).

        With ``stops`` (ascending sample indices up to ``end``) each shard pauses at every one and
        calls ``between(shard, state)`` in its own thread, without waiting for the other shards
        (the Lyapunov shadows are renormalised so)."""
        if not self._buffers:
            self._buffers = [launcher.series_buffer(samples_max) for launcher in self.launchers]
        begin = self.sample_index
        jobs = [(k, launcher, state, end, buffer, stops, between)
                for k, (launcher, state, buffer) in enumerate(zip(self.launchers, self.states, self._buffers))]
        if self._stack:
            done = run_with_stack(_advance_with_stops, jobs, self._stack)
        elif self._pool is None:
            done = [_advance_with_stops(*job) for job in jobs]
        else:
            done = [future.result() for future in [self._pool.submit(_advance_with_stops, *job) for job in jobs]]
        counted = max(0, min(end, self._sample_count - 1) - begin)
        for k, (spent, _) in enumerate(done):
            self._seconds[k] += spent
            self._particle_steps[k] += self._work[k] * counted
        if not self.features.series:
            return None
        return self._gather([host for _, host in done])

    def shares(self) -> list[DeviceShare]:
        """Each device shard's device, columns, share of the work and progress so far (empty for a
        run on one device, whether in one shard or in CPU thread shards)."""
        if len(self.columns) == 1 or not self._per_device:
            return []
        total = sum(self._work) or 1.0
        return [DeviceShare(device=dev, card=card, columns=len(cols), share=work / total, weight=weight, particle_steps=steps, seconds=spent)
                for dev, card, cols, work, weight, steps, spent in zip(self.devices, self._cards, self.columns, self._work, self.weights,
                                                                       self._particle_steps, self._seconds)]

    def accumulators(self) -> np.ndarray:
        """Every column's accumulators, shape (slot, column)."""
        return self._gather([state.acc.numpy() for state in self.states])

    def arrays(self) -> HostState:
        """The whole state as host arrays."""
        return join_arrays([state.to_arrays() for state in self.states], self.features, self.columns)

    def _gather(self, parts: list[np.ndarray]) -> np.ndarray:
        """Shards' arrays whose axis 1 runs over their columns, put back in column order."""
        if len(parts) == 1:
            return parts[0]
        whole = np.empty((parts[0].shape[0], self.count, *parts[0].shape[2:]), dtype=parts[0].dtype)
        for part, cols in zip(parts, self.columns):
            whole[:, cols] = part
        return whole

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()


_STACK_LOCK = threading.Lock()


def run_with_stack(function: Callable, jobs: Sequence[tuple], stack: int) -> list:
    """``[function(*job) for job in jobs]``, the jobs side by side, each in a thread of its own
    started with ``stack`` bytes of stack; a job's exception is raised here, after every thread
    has finished."""
    results: list = [None] * len(jobs)
    errors: list[BaseException] = []

    def work(k: int, job: tuple) -> None:
        try:
            results[k] = function(*job)
        except BaseException as error:  # re-raised in the calling thread
            errors.append(error)

    threads = []
    for k, job in enumerate(jobs):
        with _STACK_LOCK:  # threading.stack_size is process-wide: set it only around this start
            previous = threading.stack_size(stack)
            try:
                thread = threading.Thread(target=work, args=(k, job), name=f"colsim-shard-{k}", daemon=True)
                thread.start()
            finally:
                threading.stack_size(previous)
        threads.append(thread)
    for thread in threads:
        thread.join()
    if errors:
        raise errors[0]
    return results


def _advance_with_stops(shard: int, launcher: ChunkLauncher, state: State, end: int, buffer: wp.array, stops: Sequence[int],
                        between: Callable[[int, State], None] | None) -> tuple[float, np.ndarray | None]:
    """One shard's chunk: :func:`advance_shard` up to each stop (its samples at their place in
    ``buffer``) and ``between(shard, state)`` there; the wall time [s] and the chunk's samples."""
    if not stops:
        return advance_shard(launcher, state, end, buffer)
    begin, spent = state.sample_index, 0.0
    for stop in (*(s for s in stops if s < end), end):
        if stop > state.sample_index:
            offset = state.sample_index - begin
            seconds, _ = advance_shard(launcher, state, stop, buffer if offset == 0 else buffer[:, :, offset:], fetch=False)
            spent += seconds
        if between is not None:
            between(shard, state)
    return spent, buffer.numpy() if launcher.features.series else None
