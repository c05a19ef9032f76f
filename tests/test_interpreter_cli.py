"""`workbench check FILE` end to end, through the console script's main()."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
MAIN = "from workbench.cli import main; main()"


@pytest.fixture
def workbench(workbench_cli):
    """``workbench ARGS`` in this process, through the console script's main()."""
    return workbench_cli


def test_check_clean_program_exits_0_with_a_summary(workbench):
    result = workbench("check", str(EXAMPLES / "square.rob"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"{EXAMPLES / 'square.rob'}: ok (13 statements, 0 labels)"


def test_check_reports_every_problem_with_source_and_caret(tmp_path, workbench):
    bad = tmp_path / "bad.rob"
    bad.write_text("LOGON 1\nGO 1 2 3\nGOTO 99\nNEXT\n  RUN x\n")
    result = workbench("check", str(bad))
    assert result.returncode == 1
    lines = result.stdout.splitlines()
    assert lines[0] == f"{bad}:2:1: error: GO takes 4 parameters (x y theta e), got 3"
    assert lines[1:3] == ["    GO 1 2 3", "    ^"]
    assert lines[3] == f"{bad}:3:6: error: GOTO 99: no line has label 99"
    assert lines[4:6] == ["    GOTO 99", "         ^"]
    assert lines[6] == f"{bad}:4:1: error: NEXT without FOR"
    assert lines[9].startswith(f"{bad}:5:3: error: RUN is a mode command")
    assert lines[-1] == f"{bad}: 4 errors"
    assert "Traceback" not in result.stderr


def test_check_does_not_import_rerun_pandas_or_matplotlib():
    code = (
        "import sys\n"
        "from workbench.cli import main\n"
        f"sys.argv = ['workbench', 'check', {str(EXAMPLES / 'square.rob')!r}]\n"
        "try:\n    main()\nexcept SystemExit as exc:\n    code = exc.code\n"
        "heavy = sorted(m for m in sys.modules\n"
        "               if m.split('.')[0] in ('rerun', 'pandas', 'matplotlib'))\n"
        "print('HEAVY', heavy)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120)
    assert "HEAVY []" in result.stdout, result.stdout + result.stderr


@pytest.mark.parametrize(
    ("make", "expect"),
    [
        (lambda d: d / "missing.rob", "missing.rob: no such program file"),
        (lambda d: d, "is a directory"),
    ],
)
def test_check_unreadable_input_is_a_clear_message(tmp_path, make, expect, workbench):
    result = workbench("check", str(make(tmp_path)))
    assert result.returncode == 1
    assert expect in result.stderr
    assert result.stderr.startswith("workbench: error: ")
    assert "Traceback" not in result.stderr


def test_check_non_utf8_file_names_the_byte(tmp_path, workbench):
    path = tmp_path / "latin.rob"
    path.write_bytes(b"LOGON 1\nA = 1 ' caf\xe9\n")
    result = workbench("check", str(path))
    assert result.returncode == 1
    assert f"{path}: not UTF-8 text (byte 0xe9 at offset 19, line 2)" in result.stderr


def test_check_survives_garbage_huge_lines_and_deep_nesting(tmp_path, workbench):
    garbage = tmp_path / "garbage.rob"
    garbage.write_bytes(bytes(range(256)) * 40)
    huge = tmp_path / "huge.rob"
    huge.write_text("A = 1\n" + "B" * 500_000 + "\nGO\n")
    deep = tmp_path / "deep.rob"
    deep.write_text("A = " + "(" * 4000 + "1" + ")" * 4000 + "\n")
    for path in (garbage, huge, deep):
        result = workbench("check", str(path))
        assert result.returncode == 1, path
        assert "Traceback" not in result.stdout + result.stderr
    result = workbench("check", str(huge))
    assert f"{huge}:2:1: error: line is too long (500000 characters" in result.stdout
    assert f"{huge}:3:1: error: GO takes 4 parameters" in result.stdout
    assert max(len(line) for line in result.stdout.splitlines()) < 200
    assert "nested too deeply" in workbench("check", str(deep)).stdout


def test_check_with_typer_runner_after_register():
    from typer.testing import CliRunner

    import workbench.cli as cli

    cli._register()
    result = CliRunner().invoke(cli.app, ["check", str(EXAMPLES / "patrol.rob")])
    assert result.exit_code == 0
    assert "ok (14 statements, 2 labels)" in result.output


def test_a_program_over_the_stated_limits_is_refused_before_it_is_parsed(tmp_path, workbench):
    from interpreter.tokens import MAX_LINES, MAX_PROGRAM_BYTES

    big = tmp_path / "big.rob"
    big.write_text("LOGON 1\n" * (MAX_PROGRAM_BYTES // 8 + 1))
    result = workbench("check", str(big))
    assert result.returncode == 1 and result.stdout == ""
    assert result.stderr == (f"workbench: error: {big}: larger than 1 MB, too large for a "
                             "program file\n")
    long = tmp_path / "long.rob"
    long.write_text("LOGON 1\n" * (MAX_LINES + 1))
    result = workbench("check", str(long))
    assert result.returncode == 1
    assert result.stdout.splitlines()[0] == (
        f"{long}:{MAX_LINES + 1}:1: error: program is too long ({MAX_LINES + 1} lines; the "
        f"limit is {MAX_LINES})")
    assert workbench("check", str(tmp_path / "ok.rob")).returncode == 1  # missing: a message
    (tmp_path / "ok.rob").write_text("LOGON 1\n" * MAX_LINES)
    assert workbench("check", str(tmp_path / "ok.rob")).returncode == 0  # at the limit: fine
