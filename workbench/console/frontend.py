"""The command viewport: reads lines (a terminal with readline, or a script on stdin), hands
them to the engine, and carries out the parts that need the terminal: EDIT (the editor),
GRAPHIC (the layout editor's line loop), the raw arrow keys of MANUAL mode, and the status
viewport at the top of the screen.

Scripted (stdin not a terminal): no prompt, no viewport, plain replies one per command.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from robot.units import mm_to_cm
from workbench.console import parser as p
from workbench.console.engine import Engine, EnterGraphic, LeaveGraphic, ManualKey
from workbench.console.errors import ConsoleError
from workbench.console.keys import KEY_MOVES, KeyDecoder, cbreak, read_keys
from workbench.console.viewport import Painter

if TYPE_CHECKING:
    from workbench.layout.commands import GraphicSession

PROMPTS = {"EXECUTION": "workbench> ", "SIMULATION": "simulation> ", "GRAPHIC": "graphic> "}
PASS_THROUGH = {"STATUS", "WAIT", "BREAK", "EXIT"}
"""Console words still understood in GRAPHIC mode, besides the fast commands (none is a
layout editing verb; there ``quit`` leaves GRAPHIC mode, EXIT the workbench)."""


def _isatty(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class Output:
    """Where every line goes; on a terminal it keeps the prompt line intact."""

    def __init__(self, stream: TextIO, interactive: bool) -> None:
        self.stream = stream
        self.interactive = interactive and _isatty(stream)
        self.lock = threading.Lock()
        self.prompt: str | None = None  # set while the user is typing at a prompt
        self.held: list[str] | None = None  # lines kept back while an editor has the screen

    def line(self, text: str) -> None:
        """Write one line (thread-safe)."""
        with self.lock:
            if self.held is not None:
                self.held.append(text)
                return
            if self.interactive and self.prompt is not None:
                import readline

                self.stream.write(f"\r\033[K{text}\n{self.prompt}{readline.get_line_buffer()}")
            else:
                self.stream.write(text + "\n")
            self.stream.flush()

    def hold(self) -> None:
        """Keep lines back (an editor has the terminal)."""
        with self.lock:
            self.held = []

    def release(self) -> None:
        """Write the lines kept back."""
        with self.lock:
            held, self.held = self.held or [], None
        for text in held:
            self.line(text)


class Console:
    """The line loop over ``engine``; :meth:`run` returns the exit code."""

    def __init__(self, engine: Engine, output: Output, stdin: TextIO, interactive: bool
                 ) -> None:
        self.engine = engine
        self.output = output
        self.stdin = stdin
        self.interactive = interactive
        self.graphic: GraphicSession | None = None  # while in GRAPHIC mode
        self.painter: Painter | None = None
        if interactive and _isatty(output.stream):
            self.painter = Painter(output.stream, lambda: engine.snapshot.lines(),
                                   output.lock)

    def emit(self, text: str) -> None:
        """One line of output."""
        self.output.line(text)

    # ------------------------------------------------------------------ loop

    def run(self) -> int:
        """Read and carry out lines until EXIT or end of input."""
        if self.painter is not None:
            self.output.stream.write("\033[2J")
            self.painter.setup()
            self.painter.start()
        if self.interactive:
            import readline  # noqa: F401  (line editing and history for input())

            self.emit("workbench console: HELP lists the commands; EXIT or Ctrl-D leaves, "
                      "Ctrl-C stops running programs")
        try:
            while True:
                line = self._read()
                if line is None:
                    self.engine.call(p.Verb("EXIT"))
                    break
                try:
                    keep = self.handle(line)
                except KeyboardInterrupt:  # Ctrl-C outside a WAIT (an editor, the key mode)
                    self._after_ctrl_c()
                    self.engine.interrupt()
                    keep = True
                except Exception as exc:  # never a traceback: a terminal or file gone, ...
                    self.emit(f"error: {type(exc).__name__}: {exc}; the session goes on")
                    keep = True
                if not keep:
                    break
        finally:
            if self.painter is not None:
                self.painter.teardown()
        return 0

    def _read(self) -> str | None:
        """The next line, None at end of input; Ctrl-C at the prompt interrupts programs."""
        while True:
            try:
                if not self.interactive:
                    raw = self.stdin.readline()
                    return raw.rstrip("\r\n") if raw else None
                if self.painter is not None and self.painter.needs_setup():
                    self.painter.setup()
                mode = "GRAPHIC" if self.graphic is not None else self.engine.snapshot.mode
                prompt = PROMPTS.get(mode, "workbench> ")
                self.output.prompt = prompt
                try:
                    return input(prompt)
                finally:
                    self.output.prompt = None
            except KeyboardInterrupt:
                if self.interactive:
                    self.output.stream.write("^C\n")
                self.engine.interrupt()
            except EOFError:
                if self.interactive:
                    self.output.stream.write("\n")
                return None

    def handle(self, line: str) -> bool:
        """Carry out one line; False when the console is to end."""
        if p.is_blank(line):
            return True
        word = line.split()[0]
        if (self.graphic is not None and word.upper() not in PASS_THROUGH
                and not p.is_fast_command(word)):
            self._graphic_line(line)
            return True
        try:
            item = p.parse_line(line)
        except ConsoleError as exc:
            self.emit(f"error: {exc}")
            return True
        if isinstance(item, p.Verb) and item.name == "HELP":
            for text in p.help_text().splitlines():
                self.emit(text)
            self.emit("ok")
            return True
        if isinstance(item, p.Verb) and item.name == "KEYS":
            self._keys_command()
            return True
        if isinstance(item, p.EditFile):
            self._edit(item.path)
            return True
        if isinstance(item, p.PlanFile):
            self._plan(item)
            return True
        if isinstance(item, p.GraphicFile):
            self._enter_graphic(item.path)
            return True
        outcome = self.engine.call(item, on_ctrl_c=self._after_ctrl_c)
        if outcome.action == "exit":
            return False
        if outcome.action == "manual" and self.interactive:
            self._key_mode(outcome.data)
        return True

    def _after_ctrl_c(self) -> None:
        if self.output.interactive:
            self.emit("")  # the terminal echoed ^C without a newline

    # ------------------------------------------------------------------ MANUAL keys

    def _keys_command(self) -> None:
        if not self.interactive:
            self.emit("error: KEYS needs a terminal; in a script use MOVE d (d = 1..8)")
            return
        manual = self.engine.snapshot.manual
        if manual is None:
            self.emit("error: no robot is in MANUAL mode: type MANUAL n first")
            return
        self._key_mode(manual)

    def _key_mode(self, robot_id: int) -> None:
        """Arrow keys drive ``robot_id`` until q, Esc, Enter, a (AUTO) or Ctrl-C."""
        self.emit(f"MANUAL robot {robot_id}: arrows drive it (Home PgUp End PgDn: diagonals; "
                  "1..8: moves); a = AUTO, q/Esc/Enter = back to the prompt")
        fd = self.stdin.fileno()
        decoder = KeyDecoder()
        with cbreak(fd):
            while True:
                try:
                    keys = read_keys(fd, decoder)
                except KeyboardInterrupt:
                    self.engine.interrupt()
                    return
                for key in keys:
                    direction = KEY_MOVES.get(key) or (int(key) if key in "12345678" and
                                                       len(key) == 1 else 0)
                    if direction:
                        if not self.engine.call(ManualKey(direction)).ok:
                            return
                    elif key in ("a", "A"):
                        self.engine.call(p.parse_line(f"AUTO {robot_id}"))
                        return
                    elif key in ("q", "Q", "esc", "enter", "ctrl-d"):
                        self.emit(f"ok: robot {robot_id} stays in MANUAL (AUTO {robot_id} "
                                  f"resumes; KEYS drives it again)")
                        return
                    elif key == "ctrl-c":
                        self.engine.interrupt()
                        return

    # ------------------------------------------------------------------ EDIT

    def _edit(self, path: Path) -> None:
        command = editor_command()
        if command is None:
            self.emit("error: no editor: set $VISUAL or $EDITOR (e.g. export EDITOR=nano)")
            return
        argv = [*command, str(path)]
        try:
            if self.interactive:
                self.output.hold()
                if self.painter is not None:
                    self.painter.suspended = True
                    self.output.stream.write("\033[r")
                    self.output.stream.flush()
                try:
                    result = subprocess.run(argv, check=False)
                finally:
                    if self.painter is not None:
                        self.painter.suspended = False
                        self.output.stream.write("\033[2J")
                        self.painter.setup()
                    self.output.release()
            else:
                result = subprocess.run(argv, stdin=subprocess.DEVNULL, stdout=sys.stderr,
                                        check=False)
        except OSError as exc:
            self.emit(f"error: cannot start the editor {command[0]!r}: "
                      f"{exc.strerror or exc}; set $VISUAL or $EDITOR")
            return
        if result.returncode != 0:
            self.emit(f"event: the editor {command[0]!r} exited with status "
                      f"{result.returncode}")
        self._check(path)

    # ------------------------------------------------------------------ PLAN

    def _plan(self, item: p.PlanFile) -> None:
        """Plan in the layout in use and put the program into EDIT's buffer (the file), then
        EDIT it (at a terminal) or check it (from a pipe)."""
        from robot.errors import LocomotionError
        from robot.files import write_atomic
        from workbench.errors import user_message
        from workbench.planning.errors import PlanError
        from workbench.planning.planner import legs_text, plan_words

        engine = self.engine
        layout = engine.session.layout
        if layout is None:
            self.emit("error: PLAN needs a layout: start the console with --layout FILE, or "
                      "GRAPHIC FILE")
            return
        here = None
        rid = engine.targets.slow
        if rid is not None and rid in engine.session.handles:
            here = engine.session.handles[rid].latest().estimated
        try:
            result = plan_words(layout, layout.name or "the layout", item.start, item.goal,
                                engine.profile, engine.profile.name, here=here,
                                start_option="FROM", goal_option="TO",
                                output=str(item.path))
            write_atomic(item.path, result.text, PlanError)
        except LocomotionError as exc:
            self.emit(f"error: {user_message(exc)}")
            return
        self.emit(f"ok: {item.path}: {legs_text(len(result.legs))}, "
                  f"{mm_to_cm(result.length_mm):.1f} cm; in simulation the body keeps "
                  f"{mm_to_cm(result.drive.min_clearance_mm):.1f} cm")
        for change in result.changes:
            self.emit(f"event: the check changed: {change}")
        if self.interactive:
            self._edit(item.path)
        else:
            self._check(item.path)

    def _check(self, path: Path) -> None:
        from interpreter import check
        from workbench.programs import read_text

        if not path.exists():
            self.emit(f"error: {path}: no such file (the editor did not save it)")
            return
        try:
            source = read_text(path)
        except Exception as exc:
            self.emit(f"error: {exc}")
            return
        diagnostics = check(source, str(path))
        for diag in diagnostics:
            for text in diag.format(source).splitlines():
                self.emit(text)
        n = len(diagnostics)
        if n:
            self.emit(f"error: {path}: {n} error{'s' if n != 1 else ''}; EDIT {path} to fix")
        else:
            self.emit(f"ok: {path}: no problems found; RUN {path} runs it")

    # ------------------------------------------------------------------ GRAPHIC

    def _enter_graphic(self, path: Path) -> None:
        from workbench.layout import GraphicSession

        try:
            session = GraphicSession(path)
        except Exception as exc:
            self.emit(f"error: {exc}")
            return
        if not self.engine.call(EnterGraphic()).ok:
            return
        self.graphic = session
        state = "new file" if not path.exists() else f"{len(session.layout.items)} items"
        self.emit(f"ok: GRAPHIC mode: editing {path} ({state}); help lists the editing "
                  "commands, done saves and returns, quit returns without saving")

    def _graphic_line(self, line: str) -> None:
        from workbench.layout import parse_edit

        session = self.graphic
        assert session is not None
        try:
            verb = parse_edit(line)
            text = session.feed(line)
        except Exception as exc:
            self.emit(f"error: {exc}")
            return
        if session.finished:
            self.graphic = None
            keep = verb is not None and verb.verb == "done"
            self.engine.call(LeaveGraphic(text, session.layout if keep else None))
            return
        if "\n" in text:
            for part in text.splitlines():
                self.emit(part)
            self.emit("ok")
        else:
            self.emit("ok" if text in ("", "ok") else f"ok: {text}")


def editor_command() -> list[str] | None:
    """$VISUAL, else $EDITOR (split like a shell would), else nano or vi if installed."""
    for name in ("VISUAL", "EDITOR"):
        value = os.environ.get(name, "").strip()
        if value:
            try:
                words = shlex.split(value)
            except ValueError:
                words = value.split()
            if words:
                return words
    for fallback in ("nano", "vi"):
        found = shutil.which(fallback)
        if found:
            return [found]
    return None


class _Terminated(Exception):
    """SIGTERM: end the console as EXIT does (the recording gets closed)."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise _Terminated


def run_console(specs: list[str], *, profile: str = "ideal", seed: int = 0,
                layout_path: Path | None = None, stdin: TextIO | None = None,
                stdout: TextIO | None = None, interactive: bool | None = None,
                save: Path | None = None, spawn: bool = False,
                connect: bool | str | None = None, dialect: str = "paper"
                ) -> int:
    """Build the session of ``specs`` and run the console on it; the exit code.

    ``interactive`` defaults to whether stdin is a terminal. The clock is paced to the wall
    clock when interactive or when any robot is serial, else it moves only in WAIT.
    ``save``/``spawn``/``connect`` record the session to Rerun (workbench.recording).
    ``dialect`` is the wire dialect of serial robots.
    """
    import math
    import signal

    from robot.profile import load_profile
    from workbench.recording.options import recorder_from_options
    from workbench.runner import make_session

    stdin = stdin or sys.stdin
    stdout = stdout or sys.stdout
    if interactive is None:
        interactive = stdin.isatty()
    prof = load_profile(profile)
    layout = None
    if layout_path is not None:
        from workbench.layout import load

        layout = load(layout_path)
    session = make_session(specs, profile=profile, seed=seed, max_s=math.inf, dialect=dialect)
    session.layout = layout
    serial = any(h.paced for h in session.handles.values())
    output = Output(stdout, interactive)
    recorder = None
    try:
        recorder = recorder_from_options(save, spawn, connect, name="console")
    except Exception:
        session.close()
        raise
    on_layout = None
    if recorder is not None:
        from workbench.recording.entities import log_layout

        rec = recorder.rec

        def on_layout(new: object) -> None:
            log_layout(rec, new)

    engine = Engine(session, out=output.line, clock="realtime" if interactive or serial
                    else "manual", profile=prof, seed=seed, on_layout=on_layout)
    if recorder is not None:
        recorder.attach(session)
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    engine.start()
    code = 0
    try:
        code = Console(engine, output, stdin, interactive).run()
    except _Terminated:
        code = 143
    finally:
        engine.stop()
        try:
            if recorder is not None:
                recorder.close()
        finally:
            session.close()
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)
    return code
