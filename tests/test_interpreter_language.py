"""Statements, control flow, variables and the command stream of the robot language."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from interpreter import Evaluator, ProgramRuntimeError, parse
from robot import commands as rc
from tests.interpreter_helpers import commands, final

ROOT = Path(__file__).resolve().parents[1]


def test_square_program_of_figure_9_yields_the_exact_command_stream():
    source = (ROOT / "examples" / "square.rob").read_text()
    got = commands(source)
    side = rc.GoRel(0.0, 1000.0, math.radians(90), -200.0)
    assert got == [
        (1, rc.Logon()),
        (1, rc.SetPose(0.0, 0.0, 0.0)),
        (1, rc.GSetPose(0.0, 0.0, 0.0)),
        (1, rc.Go(1000.0, 0.0, 0.0, -200.0)),
        (1, side),
        (1, side),
        (1, side),
        (1, rc.Stop(0.0, 0.0, math.radians(-90))),
    ]


def test_square_program_is_the_papers_text_verbatim():
    text = (ROOT / "examples" / "square.rob").read_text()
    assert text.splitlines() == [
        "LOGON 1", "SET 1 0 0 0", "GSET 1 0 0 0", "X = 0", "Y = 100", "Q = 90", "E = -20",
        "GO 100 0 0 E", "FOR i = 1 TO 3", " GOREL X Y Q E", "NEXT", "STOP 0 0 -90", "END",
    ]


def test_go_converts_cm_and_degrees_to_mm_and_radians_once():
    assert commands("LOGON 1\nGO 100 0 0 -20\n")[1] == (1, rc.Go(1000.0, 0.0, 0.0, -200.0))
    (_, go), = commands("LOGON 3\nGO 1 -2 45 7\n")[1:]
    assert go == rc.Go(10.0, -20.0, math.radians(45), 70.0)


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("GO 10 20 30 40", rc.Go(100.0, 200.0, math.radians(30), 400.0)),
        ("GOREL 10 20 30 40", rc.GoRel(100.0, 200.0, math.radians(30), 400.0)),
        ("STOP 10 20 30", rc.Stop(100.0, 200.0, math.radians(30))),
        ("SPIN -90", rc.Spin(math.radians(-90))),
        ("VELOCITY 300", rc.Velocity(300.0)),
    ],
)
def test_every_slow_command_goes_to_the_logged_on_robot(line, expected):
    assert commands(f"LOGON 4\n{line}\n") == [(4, rc.Logon()), (4, expected)]


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("LOGON 2", rc.Logon()),
        ("LOGOFF 2", rc.Logoff()),
        ("MANUAL 2", rc.Manual()),
        ("AUTO 2", rc.Auto()),
        ("GET 2", rc.Get()),
        ("GGET 2", rc.GGet()),
        ("SET 2 10 -20 90", rc.SetPose(100.0, -200.0, math.radians(90))),
        ("GSET 2 10 -20 90", rc.GSetPose(100.0, -200.0, math.radians(90))),
        ("HOLD 2", rc.Hold()),
        ("START 2", rc.Start()),
        ("CANCEL 2", rc.Cancel()),
    ],
)
def test_every_fast_command_carries_the_robot_it_names(line, expected):
    assert commands(f"LOGON 7\n{line}\n")[1] == (2, expected)


def test_parameters_are_expressions():
    got = commands("LOGON 1\nA = 5\nGO A*2 (A+1) -A 2^3\nSET A-4 A A A\n")
    assert got[1] == (1, rc.Go(100.0, 60.0, math.radians(-5), 80.0))
    assert got[2] == (1, rc.SetPose(50.0, 50.0, math.radians(5)))


def test_a_sign_after_space_starts_a_new_parameter_but_spaced_operators_join():
    assert commands("LOGON 1\nSTOP 0 0 -90\n")[1][1] == rc.Stop(0.0, 0.0, math.radians(-90))
    assert commands("LOGON 1\nA=1\nSTOP A - 1 A -1\n")[1][1] == rc.Stop(0.0, 10.0, math.radians(-1))
    assert commands("LOGON 1\nSTOP 5-1 0 0\n")[1][1] == rc.Stop(40.0, 0.0, 0.0)
    assert commands("LOGON 1\nSTOP 1, -2, 3\n")[1][1] == rc.Stop(10.0, -20.0, math.radians(3))


def test_multi_robot_program_sends_slow_commands_to_the_latest_logon():
    got = commands(
        "LOGON 1\nGO 10 0 0 0\nLOGON 2\nGO 20 0 0 0\nGET 1\nLOGOFF 2\nSPIN 90\nLOGON 2\nSPIN 45\n"
    )
    assert got == [
        (1, rc.Logon()),
        (1, rc.Go(100.0, 0.0, 0.0, 0.0)),
        (2, rc.Logon()),
        (2, rc.Go(200.0, 0.0, 0.0, 0.0)),
        (1, rc.Get()),
        (2, rc.Logoff()),
        (1, rc.Spin(math.radians(90))),  # robot 1 is the latest still logged on
        (2, rc.Logon()),
        (2, rc.Spin(math.radians(45))),
    ]


def test_fast_and_slow_commands_come_out_in_program_order():
    got = commands("LOGON 1\nGO 10 0 0 0\nGET 1\nSTOP 0 0 0\nGGET 1\n")
    assert [c.mnemonic for _, c in got] == ["LOGON", "GO", "GET", "STOP", "GGET"]


def test_assignment_and_variables_are_case_blind():
    ev = final("a = 3\nB = A + 1\nc = b * a\n")
    assert (ev.state.variable("A"), ev.state.variable("b"), ev.state.variable("C")) == (3, 4, 12)
    assert ev.state.variables[:4] == [3, 4, 12, 0]


def test_keywords_are_case_blind():
    got = commands("logon 1\nfor i = 1 to 2\n  Go I 0 0 0\nnext I\neNd\n")
    assert [c for _, c in got][1:] == [rc.Go(10.0, 0, 0, 0), rc.Go(20.0, 0, 0, 0)]


def test_for_runs_from_a_to_b_inclusive_and_leaves_the_variable_past_b():
    ev = final("S = 0\nFOR I = 1 TO 4\nS = S + I\nNEXT\n")
    assert ev.state.variable("S") == 10
    assert ev.state.variable("I") == 5


def test_for_with_start_above_limit_runs_zero_times():
    ev = final("S = 0\nFOR I = 5 TO 1\nS = S + 1\nNEXT I\nT = 1\n")
    assert (ev.state.variable("S"), ev.state.variable("I"), ev.state.variable("T")) == (0, 5, 1)


def test_for_evaluates_its_limit_once():
    ev = final("N = 3\nS = 0\nFOR I = 1 TO N\nN = 10\nS = S + 1\nNEXT\n")
    assert ev.state.variable("S") == 3


def test_for_up_to_32767_ends_instead_of_wrapping_forever():
    ev = final("S = 0\nFOR I = 32765 TO 32767\nS = S + 1\nNEXT\n")
    assert ev.state.variable("S") == 3
    assert ev.state.variable("I") == -32768


def test_nested_for_loops_with_and_without_named_next():
    ev = final("S = 0\nFOR I = 1 TO 3\nFOR J = 1 TO 4\nS = S + 1\nNEXT J\nNEXT\n")
    assert ev.state.variable("S") == 12
    assert ev.state.for_stack == []


def test_body_can_change_the_loop_variable():
    ev = final("S = 0\nFOR I = 1 TO 10\nS = S + 1\nI = I + 1\nNEXT\n")
    assert ev.state.variable("S") == 5


def test_gosub_inside_for_returns_into_the_loop():
    got = commands(
        "LOGON 1\nFOR I = 1 TO 3\nGOSUB 100\nNEXT\nEND\n100 SPIN I\nRETURN\n"
    )
    assert [c for _, c in got[1:]] == [rc.Spin(math.radians(d)) for d in (1, 2, 3)]


def test_for_inside_a_subroutine_and_recursion_by_gosub():
    ev = final("N = 5\nF = 1\nGOSUB 10\nEND\n10 IF N < 2 THEN RETURN\nF = F * N\nN = N - 1\n"
               "GOSUB 10\nRETURN\n")
    assert ev.state.variable("F") == 120
    assert ev.state.gosub_stack == []


def test_a_recursive_subroutine_with_a_loop_keeps_each_calls_loop():
    # Each level has its own FOR K frame (the inner call does not end the caller's loop, so
    # the caller's NEXT K still works); K itself is one global variable, so the deepest level
    # leaves it at 3 and each caller's NEXT then ends its loop at once.
    ev = final("D = 0\nC = 0\nGOSUB 10\nEND\n10 D = D + 1\nFOR K = 1 TO 2\nC = C + 1\n"
               "IF D < 3 THEN GOSUB 10\nNEXT K\nD = D - 1\nRETURN\n")
    assert (ev.state.variable("C"), ev.state.variable("K")) == (4, 5)
    assert ev.state.for_stack == [] and ev.state.gosub_stack == []


def test_return_ends_loops_begun_in_the_subroutine():
    ev = final("GOSUB 10\nEND\n10 FOR I = 1 TO 5\nIF I = 2 THEN RETURN\nNEXT\n")
    assert ev.state.variable("I") == 2
    assert ev.state.for_stack == []


def test_goto_out_of_an_inner_loop_and_next_of_the_outer_loop():
    ev = final("S = 0\nFOR I = 1 TO 3\nFOR J = 1 TO 9\nIF J = 2 THEN GOTO 20\nS = S + 1\nNEXT J\n"
               "20 NEXT I\n")
    assert ev.state.variable("S") == 3
    assert ev.state.for_stack == []


def test_if_then_goto_and_then_label_shorthand():
    ev = final("I = 0\n10 I = I + 1\nIF I < 5 THEN GOTO 10\nJ = 0\n20 J = J + 2\n"
               "IF J <> 8 THEN 20\n")
    assert (ev.state.variable("I"), ev.state.variable("J")) == (5, 8)


@pytest.mark.parametrize(
    ("cond", "taken"),
    [
        ("1 = 1", True), ("1 = 2", False), ("1 < 2", True), ("2 < 1", False),
        ("2 > 1", True), ("1 > 2", False), ("1 <> 2", True), ("2 <> 2", False),
        ("2 <= 2", True), ("3 <= 2", False), ("2 >= 2", True), ("1 >= 2", False),
        ("A + 1 > A", True), ("-32768 < 32767", True), ("32767 + 1 < 0", True),
    ],
)
def test_if_compares_int16_values(cond, taken):
    ev = final(f"A = 7\nT = 0\nIF {cond} THEN T = 1\n")
    assert ev.state.variable("T") == (1 if taken else 0)


def test_if_then_any_simple_statement():
    got = commands("LOGON 1\nA = 2\nIF A = 2 THEN GO A 0 0 0\nIF A = 3 THEN SPIN 9\n"
                   "IF A > 1 THEN IF A < 3 THEN GET 1\n")
    assert [c for _, c in got] == [rc.Logon(), rc.Go(20.0, 0, 0, 0), rc.Get()]


def test_labels_mark_lines_and_blank_or_comment_lines_are_allowed():
    ev = final("GOTO 30\n10 A = 1\n\n30\nB = 2 ' comment\nREM nothing here\n"
               "40 REM labelled remark\nGOTO 50\nB = 9\n50 END\n")
    assert (ev.state.variable("A"), ev.state.variable("B")) == (0, 2)


def test_labels_compare_by_number():
    assert final("GOTO 010\nA = 1\n10 B = 1\n").state.variable("A") == 0


def test_end_stops_before_later_statements_and_running_off_the_end_stops_too():
    assert commands("LOGON 1\nEND\nGET 1\n") == [(1, rc.Logon())]
    ev = final("A = 1\n")
    assert ev.state.halted


def test_endless_patrol_streams_lazily():
    ev = Evaluator(parse("LOGON 1\n10 GO 100 0 0 0\nGO 0 0 180 0\nGOTO 10\n", "p.rob"))
    stream = iter(ev)
    got = [next(stream) for _ in range(10_002)]
    assert got[-1] == (1, rc.Go(1000.0, 0, 0, 0))
    assert not ev.state.halted
    assert ev.state.gosub_stack == [] and ev.state.for_stack == []


def test_state_pc_says_where_the_program_stands():
    ev = Evaluator(parse("LOGON 1\nA = 1\nGET 1\n", "p.rob"))
    stream = iter(ev)
    next(stream)
    assert ev.state.pc == 1
    next(stream)
    assert ev.state.pc == 3


def test_out_of_range_command_is_a_runtime_error_at_the_statement():
    ev = Evaluator(parse("LOGON 1\nVELOCITY 500\n  VELOCITY 100\n", "v.rob"))
    stream = iter(ev)
    assert next(stream) == (1, rc.Logon())
    assert next(stream) == (1, rc.Velocity(500.0))
    with pytest.raises(ProgramRuntimeError) as info:
        next(stream)
    d = info.value.diagnostic
    assert (d.filename, d.line, d.col) == ("v.rob", 3, 3)
    assert "VELOCITY 100" in d.message and "200" in d.message


def test_computed_out_of_range_velocity_is_refused_at_run_time():
    with pytest.raises(ProgramRuntimeError, match="VELOCITY 1001"):
        commands("LOGON 1\nV = 1001\nVELOCITY V\n")


@pytest.mark.parametrize(
    ("line", "shown"),
    [("GO 3277 0 0 0", "GO 3277 0 0 0"), ("STOP 0 -3300 0", "STOP 0 -3300 0"),
     ("SPIN 3277", "SPIN 3277"), ("SET 2 0 0 4000", "SET 2 0 0 4000"),
     ("GOREL 0 0 0 32767", "GOREL 0 0 0 32767")],
)
def test_positions_and_angles_beyond_the_wire_are_runtime_errors(line, shown):
    with pytest.raises(ProgramRuntimeError) as info:
        commands(f"LOGON 1\n{line}\n")
    d = info.value.diagnostic
    assert d.line == 2 and d.message.startswith(f"{shown}: the robot refuses it")


def test_largest_position_the_wire_carries_is_accepted():
    assert commands("LOGON 1\nGO 3276 -3276 3276 0\n")[1][1] == rc.Go(
        32760.0, -32760.0, math.radians(3276), 0.0)


def test_slow_command_without_logon_is_a_runtime_error():
    with pytest.raises(ProgramRuntimeError, match="no robot is logged on"):
        commands("GO 1 0 0 0\n")
    with pytest.raises(ProgramRuntimeError, match="no robot is logged on"):
        commands("LOGON 1\nLOGOFF 1\nSPIN 10\n")


def test_robot_number_must_be_positive():
    with pytest.raises(ProgramRuntimeError, match="robot numbers are 1"):
        commands("N = 0\nLOGON N\n")


def test_an_evaluator_runs_once():
    ev = Evaluator(parse("END\n", "e.rob"))
    list(ev)
    with pytest.raises(RuntimeError):
        ev.run()
