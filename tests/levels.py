"""Independent checks on tile grids (not the generator's own code): 4-connected
regions of free tiles by breadth-first search, straight wall runs."""
from __future__ import annotations

from collections import deque

import numpy as np


def regions(free: np.ndarray) -> list[set[tuple[int, int]]]:
    """The 4-connected regions of True cells."""
    h, w = free.shape
    seen = np.zeros_like(free, dtype=bool)
    out = []
    for i in range(h):
        for j in range(w):
            if free[i, j] and not seen[i, j]:
                region = set()
                q = deque([(i, j)])
                seen[i, j] = True
                while q:
                    a, b = q.popleft()
                    region.add((a, b))
                    for c, d in ((a + 1, b), (a - 1, b), (a, b + 1), (a, b - 1)):
                        if 0 <= c < h and 0 <= d < w and free[c, d] and not seen[c, d]:
                            seen[c, d] = True
                            q.append((c, d))
                out.append(region)
    return out


def diagonal_only_contacts(wall: np.ndarray) -> int:
    """2x2 windows whose two walls touch only at a corner (AW/WA and its mirror)."""
    a, b = wall[:-1, :-1], wall[:-1, 1:]
    c, d = wall[1:, :-1], wall[1:, 1:]
    return int(((a & d & ~b & ~c) | (b & c & ~a & ~d)).sum())


def is_checkerboard(mask: np.ndarray) -> bool:
    """All True cells share one colour of the chessboard, and all of that colour are True."""
    ii, jj = np.indices(mask.shape)
    parity = (ii + jj) % 2
    return any(np.array_equal(mask, parity == p) for p in (0, 1))
