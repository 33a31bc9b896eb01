"""Optimal assignment (the linear sum assignment problem) for the small matrices of tracking.

:func:`linear_sum_assignment` solves ``min sum cost[i][j]`` over one-to-one pairings of rows
and columns, with the shortest-augmenting-path form of the Hungarian method (Kuhn-Munkres,
as Jonker and Volgenant arrange it: one row is added at a time, along a shortest path of
reduced costs, with dual potentials kept feasible).  O(n^2 m) for n <= m; a tracker has a
handful of divers and boxes, so pure Python is enough and the core needs no scipy.  The
tests check it against ``scipy.optimize.linear_sum_assignment``.  Sources:
``docs/sources.md#multi-diver-tracking``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def _checked(cost: Sequence[Sequence[float]]) -> list[list[float]]:
    rows = [list(map(float, row)) for row in cost]
    width = len(rows[0]) if rows else 0
    for row in rows:
        if len(row) != width:
            raise ValueError("cost must be a rectangular matrix (rows of equal length)")
    for row in rows:
        _check_finite(row)
    return rows


def _check_finite(row: list[float]) -> None:
    if not all(map(math.isfinite, row)):
        raise ValueError("cost must hold finite numbers only")


def _solve_wide(a: list[list[float]], n: int, m: int) -> list[int]:
    """Column assigned to each row of an n x m matrix with n <= m (1-based potentials)."""
    inf = math.inf
    u = [0.0] * (n + 1)
    v = [0.0] * (m + 1)
    p = [0] * (m + 1)  # p[j]: the row (1-based) holding column j; p[0] the row being added
    way = [0] * (m + 1)
    for i in range(1, n + 1):
        p[0] = i
        j0 = 0
        minv = [inf] * (m + 1)
        used = [False] * (m + 1)
        while True:
            used[j0] = True
            i0 = p[j0]
            row = a[i0 - 1]
            delta = inf
            j1 = 0
            ui0 = u[i0]
            for j in range(1, m + 1):
                if not used[j]:
                    cur = row[j - 1] - ui0 - v[j]
                    if cur < minv[j]:
                        minv[j] = cur
                        way[j] = j0
                    if minv[j] < delta:
                        delta = minv[j]
                        j1 = j
            for j in range(m + 1):
                if used[j]:
                    u[p[j]] += delta
                    v[j] -= delta
                else:
                    minv[j] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while j0:  # augment along the path back to the root
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
    col_of_row = [-1] * n
    for j in range(1, m + 1):
        if p[j]:
            col_of_row[p[j] - 1] = j - 1
    return col_of_row


def linear_sum_assignment(cost: Sequence[Sequence[float]]) -> list[tuple[int, int]]:
    """The pairs (row, column) of a minimum-cost assignment, in row order.

    ``cost`` is a rectangular matrix (a sequence of equally long rows) of finite numbers;
    every row is paired when there are no more rows than columns, else every column.
    Equal-cost optima may pair differently from scipy's; the total cost is the same.
    Raises ValueError for a ragged or non-finite matrix.
    """
    # One row (or one column): the only augmenting path is one edge, and the solver's scan
    # keeps the first of the least costs: the first equal to the least, the costs being
    # finite.  Taken directly (a tracker's usual 1 x 1 case).
    if len(cost) == 1:
        row = list(map(float, cost[0]))
        _check_finite(row)
        if len(row) <= 1:
            return [(0, 0)] if row else []
        return [(0, row.index(min(row)))]
    a = _checked(cost)
    n = len(a)
    m = len(a[0]) if a else 0
    if n == 0 or m == 0:
        return []
    if m == 1:
        column = [row[0] for row in a]
        return [(column.index(min(column)), 0)]
    if n <= m:
        cols = _solve_wide(a, n, m)
        return [(i, j) for i, j in enumerate(cols)]
    transposed = [[a[i][j] for i in range(n)] for j in range(m)]
    rows_of_col = _solve_wide(transposed, m, n)
    return sorted((i, j) for j, i in enumerate(rows_of_col))
