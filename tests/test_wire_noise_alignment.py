"""benchmarks/bench_wire_noise.py counts lost, doubled and altered commands over a whole run by
aligning what the robot carried out with what was sent (content and order), not by position:
one lost command no longer makes every later one count as altered."""

from __future__ import annotations

from benchmarks.bench_wire_noise import align


def test_a_lost_command_is_one_lost_not_every_later_one_altered() -> None:
    got = align(list(range(100)), [k for k in range(100) if k != 40])
    assert (got.lost, got.altered, got.doubled, got.matched) == ([40], [], [], 99)


def test_a_resent_batch_counts_as_doubled_and_an_altered_value_as_altered() -> None:
    sent = list(range(10))
    done = [0, 1, 2, 3, 2, 3, 4, 5, 6, 99, 8, 9]  # 2 and 3 again; 7 arrived as 99
    got = align(sent, done)
    assert got.doubled == [4, 5] and got.altered == [(7, 9)] and got.lost == []


def test_one_value_recurring_nearby_does_not_misalign_the_rest() -> None:
    # an altered VELOCITY that happens to equal one a few commands on is one altered, not
    # a run lost and a run from nowhere
    sent = [10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
    done = [10, 11, 15, 13, 14, 15, 16, 17, 18, 19]
    got = align(sent, done)
    assert got.altered == [(2, 2)] and got.lost == [] and got.extra == []


def test_a_value_seen_long_ago_is_not_a_double() -> None:
    # VELOCITY values repeat over a long run: a stray equal to one matched 200 items back
    # came from nowhere, it is not a resend
    sent = list(range(300))
    done = [*range(250), 50, *range(250, 300)]
    got = align(sent, done)
    assert got.doubled == [] and got.extra == [250] and got.lost == []


def test_an_altered_command_right_after_lost_ones_is_paired_with_one_of_its_kind() -> None:
    # seen at 5 %: a CANCEL emptied GO and GOREL (reported), and the next GOREL arrived
    # altered; paired by position it was the GO that was altered and two GORELs lost, one of
    # them "silently" (it was in no CANCEL's list)
    sent = [("Q", 1), ("G", 2), ("R", 3), ("R", 4), ("G", 5), ("P", 6), ("G", 7), ("Q", 8)]
    done = [("Q", 1), ("R", 44), ("G", 5), ("P", 6), ("G", 7), ("Q", 8)]
    got = align(sent, done, kind=lambda item: item[0])  # type: ignore[index]
    assert got.lost == [1, 2] and got.altered == [(3, 1)] and got.extra == []
    assert align(sent, done).lost == [2, 3]  # without kinds: by position
