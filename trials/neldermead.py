"""Nelder-Mead from many starts at once: ``nelder_mead`` (below) run on every start
in lockstep (numpy arrays, one row per start), point for point the same search.

Every start takes the same steps as it would alone: the same sort of its simplex, the same
centroid (a sum over the simplex's rows in order, then a division), the same reflection,
expansion, contraction and shrink, decided by the same comparisons. The objective ``f``
takes a (k, dim) array of points and returns their k values, each the number the one-point
objective gives; each step evaluates the points of every start in one or two calls
(:data:`SPECULATE_UP_TO`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

BatchObjective = Callable[[np.ndarray], np.ndarray]
"""f(points (k, dim)) -> values (k,)."""

SPECULATE_UP_TO = 4
"""Up to this many starts, each step evaluates the reflected, expanded and contracted points
of every start in one call (a call costs more than a point); beyond, the reflections first,
then only the expansions and contractions that the starts take."""


def nelder_mead_many(f: BatchObjective, starts: np.ndarray, step: float, iters: int
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Minimise ``f`` from each row of ``starts`` (B, dim); returns (best points (B, dim),
    their values (B,)), each what ``nelder_mead(f, starts[b], step, iters)`` returns.

    The simplices are held vertex first, (dim + 1, B, dim), so that the centroid is a sum
    over the outer axis (in vertex order, as ``np.mean`` of one simplex sums it)."""
    n_starts, dim = starts.shape
    simplex = np.concatenate([starts[None], starts[None] + (step * np.eye(dim))[:, None]])
    values = np.ascontiguousarray(
        f(simplex.reshape(-1, dim)).reshape(dim + 1, n_starts).T)  # (B, dim + 1)
    each = np.arange(n_starts)
    # the moves of every start, in rows: expanded, reflected, contracted, the worst point
    moves = np.empty((4, n_starts, dim))
    expanded, reflected, contracted, worst = moves
    outcomes = np.empty((4, n_starts))  # their values
    f_expanded, f_reflected, f_contracted, f_worst = outcomes
    for _ in range(iters):
        order = np.argsort(values, axis=1)  # (B, dim + 1)
        values = values[each[:, None], order]
        simplex = simplex.reshape(-1, dim).take((order.T * n_starts + each).ravel(), axis=0
                                                ).reshape(dim + 1, n_starts, dim)
        centroid = np.add.reduce(simplex[:-1], axis=0) / dim
        np.copyto(worst, simplex[-1])
        np.subtract(centroid, worst, out=expanded)  # centroid - worst, for the next two
        np.add(centroid, expanded, out=reflected)
        np.multiply(2.0, expanded, out=expanded)
        np.add(centroid, expanded, out=expanded)
        np.subtract(worst, centroid, out=contracted)
        np.multiply(0.5, contracted, out=contracted)
        np.add(centroid, contracted, out=contracted)
        f_worst[:] = values[:, -1]
        if n_starts <= SPECULATE_UP_TO:
            # the three candidates in one call (a value depends on its point only, so
            # evaluating one a start does not take changes nothing)
            outcomes[:3] = f(moves[:3].reshape(-1, dim)).reshape(3, n_starts)
            grow = f_reflected < values[:, 0]
            shrink_in = ~grow & ~(f_reflected < values[:, -2])
        else:  # reflect, then only the expansions and contractions the starts take
            f_reflected[:] = f(reflected)
            grow = f_reflected < values[:, 0]
            shrink_in = ~grow & ~(f_reflected < values[:, -2])
            g, c = np.flatnonzero(grow), np.flatnonzero(shrink_in)
            if len(g) + len(c):
                both = f(np.concatenate((expanded[g], contracted[c])))
                f_expanded[g], f_contracted[c] = both[:len(g)], both[len(g):]
        # which move each start takes: 0 expand, 1 reflect, 2 contract, 3 shrink
        move = np.where(grow, np.where(f_expanded < f_reflected, 0, 1),
                        np.where(shrink_in, np.where(f_contracted < values[:, -1], 2, 3), 1))
        simplex[-1] = moves[move, each]
        values[:, -1] = outcomes[move, each]
        shrink = np.flatnonzero(move == 3)
        if len(shrink):
            best = simplex[:1, shrink]
            moved = best + 0.5 * (simplex[1:, shrink] - best)
            simplex[1:, shrink] = moved
            values[shrink, 1:] = f(moved.reshape(-1, dim)).reshape(dim, len(shrink)).T
    pick = np.argmin(values, axis=1)
    return simplex[pick, each], values[each, pick]


def nelder_mead(f: Callable[[np.ndarray], float], x0: np.ndarray, step: float, iters: int,
                log: Callable[[str], None]) -> tuple[np.ndarray, float]:
    """A plain Nelder-Mead minimiser (no scipy in the project): returns (best x, f(best))."""
    dim = len(x0)
    simplex = [x0] + [x0 + step * np.eye(dim)[i] for i in range(dim)]
    values = [f(x) for x in simplex]
    for it in range(iters):
        order = np.argsort(values)
        simplex = [simplex[i] for i in order]
        values = [values[i] for i in order]
        if it % 10 == 0:
            log(f"  iter {it}: best {values[0]:.4f}")
        centroid = np.mean(simplex[:-1], axis=0)
        worst = simplex[-1]
        xr = centroid + (centroid - worst)
        fr = f(xr)
        if fr < values[0]:
            xe = centroid + 2.0 * (centroid - worst)
            fe = f(xe)
            simplex[-1], values[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < values[-2]:
            simplex[-1], values[-1] = xr, fr
        else:
            xc = centroid + 0.5 * (worst - centroid)
            fc = f(xc)
            if fc < values[-1]:
                simplex[-1], values[-1] = xc, fc
            else:
                best = simplex[0]
                simplex = [best] + [best + 0.5 * (x - best) for x in simplex[1:]]
                values = [values[0]] + [f(x) for x in simplex[1:]]
    i = int(np.argmin(values))
    return simplex[i], values[i]
