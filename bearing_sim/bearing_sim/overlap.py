"""Fast /clock mode on two cores: a block's bearing model integrates on a worker thread while the
caller's thread takes the block before it through the rig's signal chain.

In /clock mode a block costs its model and then its chain, one after the other, on one core.
But the chain of block k needs only block k's model samples, and block k + 1's model only block
k's model state: so block k + 1's model can run beside block k's chain. The model kernels and
the chain's kernels are compiled without the GIL (numba ``nogil``), so the two threads run on two
cores at once; per block the stream then takes about the longer of the two instead of their sum.

The samples are those of :meth:`RigEmulator.compute` block by block, bit for bit: the same calls
with the same arguments, in the same order, on the model and on the chain; only the thread
differs. The model belongs to the worker while a block integrates: everything that touches it
(the next block, a health switch) waits for that block first.

Real time does not overlap: a block is due when its end has passed, and waiting for the next
block's states before it goes out would make it late (:meth:`RigEmulator.precompute` integrates
ahead instead).
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from typing import Dict, NamedTuple, Optional, Tuple

import numpy as np

from .model import ModelDivergedError

__all__ = ['FinishedBlock', 'ModelOverlap']


class FinishedBlock(NamedTuple):
    """A block through the model and the chain."""

    k: int                              #: its index
    samples: Dict[str, np.ndarray]      #: by sensor id [m/s^2], channels x samples
    wall_s: float                       #: its compute: model (worker) + chain, wall time [s]
    cpu_s: float                        #: the same in thread CPU time [s]


def _integrate(model, n, kt, kw) -> Tuple[np.ndarray, float, float]:
    """The worker's part: ``n`` model samples over the knots ``kt``, ``kw``, and its wall and
    thread CPU time [s]."""
    t_wall, t_cpu = time.monotonic(), time.thread_time()
    accel = model.advance(n, kt, kw).accel_m_s2
    return accel, time.monotonic() - t_wall, time.thread_time() - t_cpu


class ModelOverlap:
    """The blocks of a :class:`~bearing_sim.emulator.RigEmulator`, the model of each on a worker
    thread beside the chain of the block before it (see module doc).

    Parameters
    ----------
    emu : RigEmulator
        Started, and not integrating ahead (:meth:`~RigEmulator.precompute` is real time's).
    """

    def __init__(self, emu):
        self.emu = emu
        self._worker = ThreadPoolExecutor(1, thread_name_prefix='bearing_model')
        self._job = None        # (k, future, shaft speed per model sample) integrating now

    @property
    def pending(self) -> bool:
        """Whether a block is integrating or integrated and not finished yet (:meth:`flush`)."""
        return self._job is not None

    @property
    def integrated(self) -> bool:
        """Whether the pending block's model is done (its chain is left: :meth:`flush`)."""
        return self._job is not None and self._job[1].done()

    def next_block(self) -> Tuple[bool, Optional[FinishedBlock]]:
        """Begin block ``emu.sched.k`` and finish the block before it.

        Waits for the model of the block before (the model is then free), takes block k's
        health switch, starts its model on the worker and moves the emulator on to block
        k + 1 (:meth:`RigEmulator.advance`); then takes the block before through the chain,
        while block k integrates. The received speed must cover block k's window.

        Returns
        -------
        switched : bool
            Whether a pending health switch took effect with block k.
        finished : FinishedBlock or None
            The block before it; None when none was pending.

        Raises
        ------
        bearing_sim.model.ModelDivergedError
            The block before diverged (``exc.block``: its index); nothing of it is returned.
        """
        before = self._settle()
        emu = self.emu
        k = emu.sched.k
        switched = emu.take_health_switch()
        kt, kw, n, w = emu.model_window()
        self._job = (k, self._worker.submit(_integrate, emu.model, n, kt, kw), w)
        emu.advance()
        return switched, (self._finish(*before) if before else None)

    def flush(self) -> Optional[FinishedBlock]:
        """The pending block, finished (waits for its model); None when none is pending.

        Raises
        ------
        bearing_sim.model.ModelDivergedError
            As :meth:`next_block`.
        """
        before = self._settle()
        return self._finish(*before) if before else None

    def close(self) -> None:
        """Wait for the worker's block (if any) and stop the worker."""
        self._worker.shutdown(wait=True)

    def _settle(self):
        if self._job is None:
            return None
        k, future, w = self._job
        self._job = None
        try:
            accel, wall_s, cpu_s = future.result()
        except ModelDivergedError as exc:
            exc.block = k
            raise
        return k, accel, w, wall_s, cpu_s

    def _finish(self, k, accel, w, wall_s, cpu_s) -> FinishedBlock:
        t_wall, t_cpu = time.monotonic(), time.thread_time()
        samples = self.emu.chain.process(accel, w)
        return FinishedBlock(k, samples, wall_s + time.monotonic() - t_wall,
                             cpu_s + time.thread_time() - t_cpu)
