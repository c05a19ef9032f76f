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
"""From two up to this many starts, each step evaluates the reflected, expanded and
contracted points of every start in one call (a call costs more than a point); beyond, the
reflections first, then only the expansions and contractions that the starts take. One
start (:func:`_one_start`) evaluates as ``nelder_mead`` does, a point a call."""


def _candidates(centroid: np.ndarray, worst: np.ndarray, out: np.ndarray) -> None:
    """The expanded, reflected and contracted points into ``out[0]``, ``out[1]`` and
    ``out[2]``, each computed as ``nelder_mead`` computes it."""
    expanded, reflected, contracted = out[0], out[1], out[2]
    np.subtract(centroid, worst, out=expanded)  # centroid - worst, for the next two
    np.add(centroid, expanded, out=reflected)
    np.multiply(2.0, expanded, out=expanded)
    np.add(centroid, expanded, out=expanded)
    np.subtract(worst, centroid, out=contracted)
    np.multiply(0.5, contracted, out=contracted)
    np.add(centroid, contracted, out=contracted)


def nelder_mead_many(f: BatchObjective, starts: np.ndarray, step: float, iters: int
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Minimise ``f`` from each row of ``starts`` (B, dim); returns (best points (B, dim),
    their values (B,)), each what ``nelder_mead(f, starts[b], step, iters)`` returns.

    The simplices are held vertex first, (dim + 1, B, dim), so that the centroid is a sum
    over the outer axis (in vertex order, as ``np.mean`` of one simplex sums it). One
    start goes to :func:`_one_start`."""
    n_starts, dim = starts.shape
    if n_starts == 1:
        x, value = _one_start(f, starts[0], step, iters)
        return x[None], np.array([value])
    simplex = np.concatenate([starts[None], starts[None] + (step * np.eye(dim))[:, None]])
    values = f(simplex.reshape(-1, dim)).reshape(dim + 1, n_starts)  # vertex first too
    each = np.arange(n_starts)
    # the moves of every start, in rows: expanded, reflected, contracted, the worst point
    moves = np.empty((4, n_starts, dim))
    expanded, reflected, contracted, worst = moves
    outcomes = np.empty((4, n_starts))  # their values
    f_expanded, f_reflected, f_contracted, f_worst = outcomes
    for _ in range(iters):
        picks = np.argsort(values, axis=0)  # each start's own order, as one simplex's
        picks *= n_starts
        picks += each  # where each vertex comes from, in the flattened arrays
        values = values.take(picks)
        simplex = simplex.reshape(-1, dim).take(picks, axis=0)
        centroid = np.add.reduce(simplex[:-1], axis=0) / dim
        np.copyto(worst, simplex[-1])
        _candidates(centroid, worst, moves)
        f_worst[:] = values[-1]
        if n_starts <= SPECULATE_UP_TO:
            # the three candidates in one call (a value depends on its point only, so
            # evaluating one a start does not take changes nothing)
            outcomes[:3] = f(moves[:3].reshape(-1, dim)).reshape(3, n_starts)
        else:  # reflect, then only the expansions and contractions the starts take
            f_reflected[:] = f(reflected)
        grow = f_reflected < values[0]
        shrink_in = ~(grow | (f_reflected < values[-2]))
        if n_starts > SPECULATE_UP_TO:
            g, c = np.flatnonzero(grow), np.flatnonzero(shrink_in)
            if len(g) + len(c):
                both = f(np.concatenate((expanded[g], contracted[c])))
                f_expanded[g], f_contracted[c] = both[:len(g)], both[len(g):]
        # which move each start takes: 0 expand, 1 reflect, 2 contract, 3 shrink
        move = np.where(grow, np.where(f_expanded < f_reflected, 0, 1),
                        np.where(shrink_in, np.where(f_contracted < values[-1], 2, 3), 1))
        simplex[-1] = moves[move, each]
        values[-1] = outcomes[move, each]
        shrink = np.flatnonzero(move == 3)
        if len(shrink):
            best = simplex[:1, shrink]
            moved = best + 0.5 * (simplex[1:, shrink] - best)
            simplex[1:, shrink] = moved
            values[1:, shrink] = f(moved.reshape(-1, dim)).reshape(dim, len(shrink))
    pick = np.argmin(values, axis=0)
    return simplex[pick, each], values[pick, each]


def _one_start(f: BatchObjective, x0: np.ndarray, step: float, iters: int
               ) -> tuple[np.ndarray, float]:
    """:func:`nelder_mead_many` of one start (the fit's polish), decided on Python floats;
    the reflection first, then the expansion or the contraction if the step takes it (a
    call of one point costs less than two thirds of a call of three)."""
    dim = len(x0)
    simplex = np.concatenate([x0[None], x0 + step * np.eye(dim)])  # (dim + 1, dim)
    values = f(simplex)
    moves = np.empty((3, dim))  # expanded, reflected, contracted
    for _ in range(iters):
        order = np.argsort(values)
        simplex, values = simplex[order], values[order]
        _candidates(np.add.reduce(simplex[:-1], axis=0) / dim, simplex[-1], moves)
        f_reflected = f(moves[1:2])[0]
        if f_reflected < values[0]:
            f_expanded = f(moves[:1])[0]
            simplex[-1], values[-1] = ((moves[0], f_expanded) if f_expanded < f_reflected
                                       else (moves[1], f_reflected))
        elif f_reflected < values[-2]:
            simplex[-1], values[-1] = moves[1], f_reflected
        else:
            f_contracted = f(moves[2:])[0]
            if f_contracted < values[-1]:
                simplex[-1], values[-1] = moves[2], f_contracted
            else:  # shrink towards the best
                best = simplex[0]
                simplex[1:] = best + 0.5 * (simplex[1:] - best)
                values[1:] = f(simplex[1:])
    i = int(np.argmin(values))
    return simplex[i], float(values[i])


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
