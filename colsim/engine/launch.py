"""Thin typed wrappers around the chunk kernels: choose one, upload a model's parameters, launch chunks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import warp as wp

from .devices import device_label, resolve_devices
from .kernels.features import KernelFeatures
from .kernels.chain import SCRATCH_ROWS, chain_shape, chain_unsupported, make_chain_kernel
from .kernels.lanes import lanes_unsupported, lanes_width, make_lanes_kernel
from .kernels.structs import PARAMETERS, make_structs, real_type
from .kernels.thread import make_chunk_kernel
from .model import Model
from .state import State

__all__ = ["ChunkLauncher", "resolve_device", "choose_kernel", "lanes_pay_off", "LANES_AUTO_BLOCKS_PER_SM", "LANES_AUTO_THREADS_PER_SM",
           "LANES_AUTO_PARTICLES_MIN", "chain_pays_off", "CHAIN_AUTO_PARTICLES_MIN", "CHAIN_AUTO_LOCAL_PARTICLES"]

LANES_AUTO_BLOCKS_PER_SM = 32
"""Blocks an SM keeps resident (32 on Volta, A100 and Hopper; 16 on Turing and sm_86, 24 on sm_89)."""

LANES_AUTO_THREADS_PER_SM = 2048
"""Threads an SM keeps resident (2,048 on Volta, A100 and Hopper; 1,024–1,536 on consumer parts).

``auto`` picks the lanes kernel when every column's block can be resident at once:
``column_count ≤ sm_count × min(LANES_AUTO_BLOCKS_PER_SM, LANES_AUTO_THREADS_PER_SM // lanes_width)``,
4,224 columns on an H100 (132 SMs × 32 blocks, for 32 and 64 lanes alike).  One thread per column
then fills at most one warp per SM, a quarter of its schedulers, each waiting out the latency of a
serial step over all N spheres, while the lanes kernel steps every column in a few hundred cycles
on all SMs.  Larger sweeps run the lanes kernel in several waves while the one-thread kernel's
occupancy grows; there the measured one-thread throughput (bar 4) is kept until ``bench/lanes_gpu.py
--columns`` shows where the two cross.  The values are Hopper's, the card colsim is tuned on; on a
part with smaller limits the rule picks lanes for sweeps up to twice too large, still mostly idle
under one thread per column."""

LANES_AUTO_PARTICLES_MIN = 4
"""Fewest spheres (largest N of the sweep) for which ``auto`` picks the lanes kernel.  A lanes step
has a fixed latency whatever N (two block-wide exchanges: four barriers and two shared-memory round
trips, a few hundred cycles); a one-thread step issues ≈ 200 instructions per sphere (bar 4's count
on an H100), so from a few spheres on the lanes step is the shorter, while for one to three spheres
the exchanges cost more than the lanes save."""


def resolve_device(device: str) -> str:
    """``"auto"`` → ``"cuda:0"`` when a CUDA device is present, else ``"cpu"``; ``"cuda"`` → ``"cuda:0"``;
    several devices (``"cuda:all"``, ``"cuda:0,1"``) → their resolved label (``"cuda:0,cuda:1"``,
    :func:`colsim.engine.devices.resolve_devices`)."""
    if device == "cuda:all" or "," in device:
        return device_label(resolve_devices(device))
    if device == "auto":
        return "cuda:0" if wp.get_cuda_device_count() > 0 else "cpu"
    if device == "cuda":
        return "cuda:0"
    return device


def choose_kernel(features: KernelFeatures, requested: str, device: str, column_count: int) -> KernelFeatures:
    """The feature set with its kernel chosen: ``requested`` is ``run.kernel`` (``"auto"``,
    ``"thread"``, ``"lanes"``, ``"chain"``).  A feature set a block kernel does not support gets
    the one-thread kernel; ``auto`` picks lanes only on CUDA for a sweep too small to fill the card
    (:data:`LANES_AUTO_THREADS_PER_SM`, :data:`LANES_AUTO_PARTICLES_MIN`), and the chain kernel on
    CUDA for columns longer than the lanes kernel holds when one thread per column cannot fill the
    card (:func:`chain_pays_off`); the run's result is the same bit for bit either way."""
    kernel = "thread"
    if requested == "chain":
        if chain_unsupported(features) is None:
            kernel = "chain"
    elif requested != "thread":
        card = wp.get_device(device)
        if lanes_unsupported(features) is None:
            if requested == "lanes" or (card.is_cuda and lanes_pay_off(column_count, features.particle_max, card.sm_count)):
                kernel = "lanes"
        elif requested == "auto" and card.is_cuda and chain_unsupported(features) is None and \
                chain_pays_off(column_count, features.particle_max, card.sm_count):
            kernel = "chain"
    return replace(features, kernel=kernel)


def lanes_pay_off(column_count: int, particle_max: int, sm_count: int) -> bool:
    """Whether ``auto`` picks the lanes kernel for ``column_count`` columns of up to ``particle_max``
    spheres on a CUDA card of ``sm_count`` SMs: every column's block resident at once, and enough
    spheres to share a step (:data:`LANES_AUTO_THREADS_PER_SM`, :data:`LANES_AUTO_PARTICLES_MIN`)."""
    resident = sm_count * min(LANES_AUTO_BLOCKS_PER_SM, LANES_AUTO_THREADS_PER_SM // lanes_width(particle_max))
    return column_count <= resident and particle_max >= LANES_AUTO_PARTICLES_MIN


CHAIN_AUTO_PARTICLES_MIN = 65
"""Fewest spheres for which ``auto`` considers the chain kernel (shorter columns fit the lanes kernel)."""


CHAIN_AUTO_LOCAL_PARTICLES = 4096
"""Above this many spheres ``auto`` picks the chain kernel on CUDA however many columns there are:
the one-thread kernel would keep each column in thread-local arrays of at least 36 bytes per sphere
(overlap, velocity, force, one history value: 8 bytes each, a 4-byte flag), 150 kB at this N and
3.6 MB at N = 10⁵, against CUDA's 512 KiB of local memory per thread."""


def chain_pays_off(column_count: int, particle_max: int, sm_count: int) -> bool:
    """Whether ``auto`` picks the chain kernel for ``column_count`` columns of more spheres than
    the lanes kernel holds on a card of ``sm_count`` SMs: as for the lanes kernel, every column's
    block resident at once (``sm_count × min(LANES_AUTO_BLOCKS_PER_SM, LANES_AUTO_THREADS_PER_SM //
    B)``, B from :func:`~colsim.engine.kernels.chain.chain_shape`; 1,056 columns of 256 threads on
    an H100).  One thread per column would then fill at most a few warps per SM, each waiting out a
    serial step N sphere updates long, where a block steps ⌈N/B⌉ spheres per thread.  Columns of
    more than :data:`CHAIN_AUTO_LOCAL_PARTICLES` spheres take the chain kernel whatever their
    number (its blocks then run in waves)."""
    if particle_max > CHAIN_AUTO_LOCAL_PARTICLES:
        return True
    block_dim, _ = chain_shape(particle_max)
    resident = sm_count * min(LANES_AUTO_BLOCKS_PER_SM, LANES_AUTO_THREADS_PER_SM // block_dim)
    return particle_max >= CHAIN_AUTO_PARTICLES_MIN and column_count <= resident


class ChunkLauncher:
    """Advances a column set through chunks of sample intervals on one device.

    Args:
        model: the per-column parameters.
        features: the kernel variant (from ``model.features()``).
        device: a Warp device name (``"cpu"``, ``"cuda:0"``).
    """

    def __init__(self, model: Model, features: KernelFeatures, device: str):
        self.model = model
        self.features = features
        self.device = device
        self.lanes = features.kernel == "lanes"
        self.chain = features.kernel == "chain"
        self.scratch = None
        if self.chain:
            if wp.get_device(device).is_cpu:
                wp.config.enable_cpu_blocks = True
            self.block_dim, per_thread = chain_shape(features.particle_max)
            self.kernel = make_chain_kernel(features, per_thread)
            self.scratch = wp.zeros((len(SCRATCH_ROWS), features.particle_max, model.column_count), dtype=wp.float64, device=device)
        elif self.lanes:
            if wp.get_device(device).is_cpu:
                wp.config.enable_cpu_blocks = True  # else Warp runs tile kernels on the CPU one lane wide
            self.kernel = make_lanes_kernel(features)
            self.block_dim = lanes_width(features.particle_max)
        else:
            self.kernel = make_chunk_kernel(features)
            # CPU launches of the one-thread kernel run the block_dim=1 variant of its module: load that one, not the default
            self.block_dim = 1 if wp.get_device(device).is_cpu else None
        self.params = self._upload(model, features, device)
        with wp.ScopedDevice(device):
            phases = np.asarray(model.plan.poincare_phases or (0.0,), dtype=float)
            self.poincare_phase = wp.array(phases, dtype=wp.float64)
            self.wave_threshold = real_type(features.precision)(model.plan.wave_threshold)
        self.launches = 0

    def load(self) -> None:
        """Compile (or fetch from Warp's kernel cache) and load the kernel on the device."""
        self.kernel.module.load(wp.get_device(self.device), block_dim=self.block_dim)

    @staticmethod
    def _upload(model: Model, features: KernelFeatures, device: str):
        Params, _, _, vec_c = make_structs(features.precision, features.history_size, features.coefficient_count)
        real = real_type(features.precision)
        host_dtype = {"int": np.int32, "f64": np.float64, "real": np.float64, "coefficients": np.float64}
        with wp.ScopedDevice(device):
            p = Params()
            for parameter in PARAMETERS:
                values = parameter.values(model).astype(host_dtype[parameter.kind])
                if parameter.kind == "coefficients":  # every law's coefficients padded to the longest
                    padded = np.zeros((model.column_count, features.coefficient_count))
                    padded[:, : values.shape[1]] = values
                    values = padded
                setattr(p, parameter.name, wp.array(values, dtype=parameter.warp_type(real, vec_c)))
        return p

    def series_buffer(self, samples: int) -> wp.array:
        """A device buffer for ``samples`` samples of every recorded series."""
        shape = (max(len(self.features.series), 1), self.model.column_count, max(samples, 1))
        return wp.zeros(shape, dtype=wp.float64, device=self.device)

    def advance(self, state: State, sample_end: int, series: wp.array) -> None:
        """Record samples ``state.sample_index … sample_end − 1`` and step the state to ``sample_end``.

        The final sample of the run (index ``sample_count − 1``) is recorded without stepping.
        """
        last = self.model.sample_count - 1
        interval, rest_window = float(self.model.interval), float(self.model.plan.rest_window)
        if self.chain:
            wp.launch_tiled(self.kernel, dim=[self.model.column_count], block_dim=self.block_dim, device=self.device,
                            inputs=[self.params, state.struct, state.sample_index, sample_end, last, interval, self.wave_threshold,
                                    self.poincare_phase, rest_window, self.scratch],
                            outputs=[series, state.acc, state.particle_acc, state.poincare])
        elif self.lanes:
            wp.launch_tiled(self.kernel, dim=[self.model.column_count], block_dim=self.block_dim, device=self.device,
                            inputs=[self.params, state.struct, state.sample_index, sample_end, last, interval, self.poincare_phase, rest_window],
                            outputs=[series, state.acc, state.poincare])
        else:
            wp.launch(self.kernel, dim=self.model.column_count, device=self.device,
                      inputs=[self.params, state.struct, state.sample_index, sample_end, last, interval, self.wave_threshold,
                              self.poincare_phase, rest_window],
                      outputs=[series, state.acc, state.particle_acc, state.poincare])
        self.launches += 1
        state.sample_index = sample_end
