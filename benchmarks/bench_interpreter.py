"""Statements per second of the robot-language interpreter, beside a peer BASIC interpreter.

    python benchmarks/bench_interpreter.py [--outer N] [--inner M] [--repeat R]

Runs the same program of arithmetic and nested loops (N x M inner iterations, four
statements each) in this project's interpreter and in the peer, in one process, and prints
both rates and their ratio. Only execution is timed (each interpreter parses the program
once beforehand, as both are designed to); the best of R runs counts. Both must end with the
same variables, or the comparison is void and the script exits 1.

The peer is yabasi 2.1 (PyPI ``yabasi``, MIT; "Yet another BASIC interpreter", a Python
BASIC built on ply). It is not a dependency of the project: ``pip install yabasi==2.1``. Its
arithmetic is floating point, so its program uses ``\\`` (integer division) and ``MOD`` where
ours uses ``/`` and ``%``; the values stay within int16, so both compute the same numbers.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from interpreter import Evaluator, parse

OURS = """S = 0
T = 0
FOR I = 1 TO {n}
FOR J = 1 TO {m}
S = (S + I * J) % 1000
K = J / 3 - (I % 150) ^ 2
IF K > S THEN T = T + 1
NEXT J
NEXT I
END
"""

PEER = """10 S = 0
20 T = 0
30 FOR I = 1 TO {n}
40 FOR J = 1 TO {m}
50 S = (S + I * J) MOD 1000
60 K = J \\ 3 - (I MOD 150) ^ 2
70 IF K > S THEN T = T + 1
80 NEXT J
90 NEXT I
100 END
"""


def statements(n: int, m: int) -> int:
    """Statements the program executes: S, T, FOR I, END + per I: FOR J, NEXT I, and
    4 per inner iteration (three body statements and NEXT J)."""
    return 4 + n * (2 + 4 * m)


def run_ours(n: int, m: int) -> tuple[float, dict[str, int]]:
    """Seconds to execute the program once (parsed beforehand), and its final S, T, K."""
    program = parse(OURS.format(n=n, m=m), "bench.rob")
    ev = Evaluator(program, statement_budget=10**9)
    start = time.perf_counter()
    for _ in ev:
        pass
    elapsed = time.perf_counter() - start
    return elapsed, {v: ev.state.variable(v) for v in "STK"}


def run_peer(n: int, m: int) -> tuple[float, dict[str, int]]:
    """As run_ours, with yabasi."""
    from yabasi import bas

    lines = PEER.format(n=n, m=m).splitlines(True)
    interp = bas.Interpreter(bas.options(["bench.bas"]), test=bas.Interpreter_Test(lines))
    start = time.perf_counter()
    interp.run()
    elapsed = time.perf_counter() - start
    return elapsed, {v: int(interp.var[v]) for v in "STK"}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--outer", type=int, default=200, help="outer loop count N")
    parser.add_argument("--inner", type=int, default=100, help="inner loop count M")
    parser.add_argument("--repeat", type=int, default=5, help="runs of each; the best counts")
    args = parser.parse_args(argv)
    n, m = args.outer, args.inner
    if n < 1 or m < 1 or n * m + 1000 > 32767:
        parser.error("need N, M >= 1 and N * M <= 31767 (every value must stay within int16)")
    count = statements(n, m)
    try:
        from yabasi.Version import VERSION
    except ImportError:
        VERSION = None
    # Interleaved, so that a change in the machine's load hits both alike.
    ours_runs, peer_runs = [], []
    for _ in range(args.repeat):
        ours_runs.append(run_ours(n, m))
        if VERSION is not None:
            peer_runs.append(run_peer(n, m))
    ours_s, ours_vars = min(ours_runs, key=lambda run: run[0])
    print(f"program: {count} statements ({n} x {m} inner iterations), best of {args.repeat}")
    print(f"robot language interpreter: {count / ours_s:12,.0f} statements/s")
    if VERSION is None:
        print("peer yabasi 2.1 not installed (pip install yabasi==2.1): no comparison")
        return 0
    peer_s, peer_vars = min(peer_runs, key=lambda run: run[0])
    print(f"yabasi {VERSION} (peer):        {count / peer_s:12,.0f} statements/s")
    if peer_vars != ours_vars:
        print(f"results differ: ours {ours_vars}, peer {peer_vars}: comparison void")
        return 1
    print(f"ratio: {peer_s / ours_s:.1f}x the peer's rate (same final S, T, K: {ours_vars})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
