"""A real `workbench run --save` of the patrol, started and waited on until its partial file
has grown: what the tests that kill a recording run, or its recording process, begin with."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

from tests.console_helpers import workbench_exe
from workbench.recording.files import partial_path

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "RERUN_ANALYTICS": "false"}


def saving_patrol(target: Path, *, grown_bytes: int, env: dict[str, str] | None = None,
                  pipe: bool = False) -> subprocess.Popen[str]:
    """`workbench run examples/patrol.rob --save TARGET` (endless but for --max-s), returned
    once ``TARGET.partial.rrd`` holds more than ``grown_bytes``; its output piped when
    ``pipe`` (else dropped). Fails the test when the run ends or the file does not grow."""
    out = subprocess.PIPE if pipe else subprocess.DEVNULL
    proc = subprocess.Popen(
        [workbench_exe(), "run", "examples/patrol.rob", "--save", str(target),
         "--max-s", "100000"], cwd=ROOT, env={**ENV, **(env or {})}, stdout=out, stderr=out,
        text=True)
    partial = partial_path(target)
    try:
        deadline = time.monotonic() + 120
        while not (partial.exists() and partial.stat().st_size > grown_bytes):
            assert proc.poll() is None, "the run ended before the recording grew"
            assert time.monotonic() < deadline, "the recording did not grow"
            time.sleep(0.02)
    except BaseException:
        proc.kill()
        proc.communicate()
        raise
    return proc
