"""The simulated perception's random streams: uniform and normal blocks, drawn in a fixed order.

Each module (detector, pose) draws a fixed count of uniforms and normals per
frame from its own stream, so runs are reproducible and two profiles under one
seed share their random numbers (see :mod:`adroc.sim.perception.model`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from adroc.sim.perception import state as S

FloatArray = NDArray[np.float64]


class PairStream:
    """Uniform and normal blocks from one Generator, for frames drawing a fixed count of each.

    Blocks are drawn in the order the frames exhaust them (a frame takes its
    uniforms first), so how far ahead they are drawn does not change a number.
    """

    def __init__(self, rng: np.random.Generator, n_uniform: int, n_normal: int) -> None:
        self._rng = rng
        # A block serves this many frames (the rest of it is lost), uniforms then normals.
        self._per_block = (S.BLOCK // n_uniform, S.BLOCK // n_normal)
        self.uniforms = np.empty((0, S.BLOCK))
        self.normals = np.empty((0, S.BLOCK))
        self.frames = 0
        """Frames the blocks drawn so far are enough for."""
        self._dropped = [0, 0]  # spent blocks dropped from the front: uniforms, normals

    def drop_spent(self, ps: FloatArray, at_u: int, at_n: int) -> None:
        """Drop the blocks before the current ones (rows ``ps[at_u]``, ``ps[at_n]``) and shift.

        Spent blocks are never read again, so a long run keeps a bounded buffer.
        """
        spent_u, spent_n = max(0, int(ps[at_u])), max(0, int(ps[at_n]))
        if spent_u:
            self.uniforms = self.uniforms[spent_u:]
            ps[at_u] -= spent_u
        if spent_n:
            self.normals = self.normals[spent_n:]
            ps[at_n] -= spent_n
        self._dropped[0] += spent_u
        self._dropped[1] += spent_n

    def cover(self, frames: int) -> None:
        """Draw blocks until the first ``frames`` frames are covered.

        Block b of a kind is first needed by frame b x (frames per block), so
        the blocks are drawn in the order of those frames, uniforms first on a tie.
        """
        f_u, f_n = self._per_block
        have_u = self._dropped[0] + len(self.uniforms)  # blocks drawn so far
        have_n = self._dropped[1] + len(self.normals)
        need_u, need_n = -(-frames // f_u), -(-frames // f_n)
        order = sorted([(b * f_u, 0) for b in range(have_u, need_u)]
                       + [(b * f_n, 1) for b in range(have_n, need_n)])
        new: tuple[list[FloatArray], list[FloatArray]] = ([], [])
        for _, kind in order:
            new[kind].append(self._rng.random(S.BLOCK) if kind == 0
                             else self._rng.standard_normal(S.BLOCK))
        if new[0]:
            self.uniforms = np.concatenate([self.uniforms, np.array(new[0])])
        if new[1]:
            self.normals = np.concatenate([self.normals, np.array(new[1])])
        drawn_u = self._dropped[0] + len(self.uniforms)
        drawn_n = self._dropped[1] + len(self.normals)
        self.frames = max(self.frames, min(drawn_u * f_u, drawn_n * f_n))
