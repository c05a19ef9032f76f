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
    their values (B,)), each what ``nelder_mead(f, starts[b], step, iters)`` returns."""
    n_starts, dim = starts.shape
    simplex = np.concatenate([starts[:, None, :],
                              starts[:, None, :] + (step * np.eye(dim))[None]], axis=1)
    values = f(simplex.reshape(-1, dim)).reshape(n_starts, dim + 1)
    rows = np.arange(n_starts)[:, None]
    for _ in range(iters):
        order = np.argsort(values, axis=1)  # take_along_axis's picks, indexed directly
        simplex = simplex[rows, order]
        values = values[rows, order]
        centroid = np.add.reduce(simplex[:, :-1, :], axis=1) / dim
        worst = simplex[:, -1, :]
        reflected = centroid + (centroid - worst)
        expanded = centroid + 2.0 * (centroid - worst)
        contracted = centroid + 0.5 * (worst - centroid)
        if n_starts <= SPECULATE_UP_TO:
            # the three candidates in one call (a value depends on its point only, so
            # evaluating one a start does not take changes nothing)
            f_reflected, f_expanded, f_contracted = f(
                np.concatenate((reflected, expanded, contracted))).reshape(3, n_starts)
        else:  # reflect, then only the expansions and contractions the starts take
            f_reflected = f(reflected)
            f_expanded = np.full(n_starts, np.inf)
            f_contracted = np.full(n_starts, np.inf)
            grow = f_reflected < values[:, 0]
            shrink_in = ~grow & ~(f_reflected < values[:, -2])
            g, c = np.flatnonzero(grow), np.flatnonzero(shrink_in)
            if len(g) + len(c):
                both = f(np.concatenate((expanded[g], contracted[c])))
                f_expanded[g], f_contracted[c] = both[:len(g)], both[len(g):]
        expand = f_reflected < values[:, 0]
        accept = ~expand & (f_reflected < values[:, -2])
        better = f_expanded < f_reflected
        contract = ~expand & ~accept & (f_contracted < values[:, -1])
        shrink = np.flatnonzero(~expand & ~accept & ~contract)
        new_x = np.where((expand & better)[:, None], expanded, worst)
        new_x = np.where(((expand & ~better) | accept)[:, None], reflected, new_x)
        new_x = np.where(contract[:, None], contracted, new_x)
        new_v = np.where(expand & better, f_expanded, values[:, -1])
        new_v = np.where((expand & ~better) | accept, f_reflected, new_v)
        new_v = np.where(contract, f_contracted, new_v)
        simplex[:, -1, :] = new_x
        values[:, -1] = new_v
        if len(shrink):
            best = simplex[shrink, :1, :]
            moved = best + 0.5 * (simplex[shrink, 1:, :] - best)
            simplex[shrink, 1:, :] = moved
            values[shrink, 1:] = f(moved.reshape(-1, dim)).reshape(len(shrink), dim)
    pick = np.argmin(values, axis=1)
    return simplex[rows[:, 0], pick], values[rows[:, 0], pick]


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
