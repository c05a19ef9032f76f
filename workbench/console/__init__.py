"""The console: the paper's command viewport and status viewport, and the four modes.

    run_console(specs, profile=, seed=, layout_path=, stdin=, stdout=, interactive=) -> int
    Engine(session, out=, clock="manual"|"realtime", profile=, seed=)   the engine thread
        .start() .call(item) -> Outcome  .interrupt()  .snapshot  .close()
    parse_line(line) -> Item          one console line (workbench.console.parser)
    Snapshot.lines()                  the status viewport's lines (workbench.console.viewport)
    KeyDecoder                        terminal bytes -> key names (workbench.console.keys)

`workbench console` (workbench/cli_console.py) is the command line; docs/console.md the manual.
Modules: parser (lines -> items), engine (the thread that owns the session), simulation
(SIMULATION mode's copies), viewport (status lines and their screen region), keys (MANUAL
mode's keys), frontend (line loop, EDIT, GRAPHIC, key mode).
"""

from __future__ import annotations

from workbench.console.errors import ConsoleError

__all__ = ["ConsoleError"]
