"""Running the real `workbench console` with stdin piped, for the console tests."""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any


def workbench_exe() -> str:
    """The `workbench` console script of this environment."""
    beside = Path(sys.executable).with_name("workbench")
    return str(beside) if beside.exists() else (shutil.which("workbench") or "workbench")


def console(script: str, *args: str, cwd: Path, env: dict[str, str] | None = None,
            timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """Run `workbench console ARGS` with ``script`` on stdin; the finished process."""
    full_env = {**os.environ, "RERUN_ANALYTICS": "false", **(env or {})}
    return subprocess.run([workbench_exe(), "console", *args], input=script, text=True,
                          capture_output=True, cwd=cwd, env=full_env, timeout=timeout,
                          check=False)


def write(path: Path, text: str) -> Path:
    """Write ``text`` (dedented lines) to ``path``."""
    path.write_text("\n".join(line.strip() for line in text.strip().splitlines()) + "\n")
    return path


def console_in_process(script: str, *specs: str, cwd: Path, seed: int = 0,
                       **options: Any) -> list[str]:
    """The same console loop without a new process (faster): the output lines."""
    from workbench.console.frontend import run_console

    out = io.StringIO()
    here = Path.cwd()
    os.chdir(cwd)
    try:
        run_console(list(specs), seed=seed, stdin=io.StringIO(script), stdout=out,
                    interactive=False, **options)
    finally:
        os.chdir(here)
    return out.getvalue().splitlines()
