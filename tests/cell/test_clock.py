"""The run clock, and the hand-moved wall clock the coordinator's tests run on."""

from __future__ import annotations

from cokitting.cell.clock import ManualTime, RunClock


def test_timers_run_in_time_order_when_time_is_moved_past_them() -> None:
    time = ManualTime(100.0)
    ran: list[tuple[str, float]] = []
    time.call_later(2.0, lambda: ran.append(("b", time.time())))
    time.call_later(1.0, lambda: ran.append(("a", time.time())))
    cancelled = time.call_later(1.5, lambda: ran.append(("never", time.time())))
    cancelled.cancel()
    assert time.next_due == 101.0
    time.advance(0.5)
    assert ran == [] and time.time() == 100.5
    time.advance(5.0)
    assert ran == [("a", 101.0), ("b", 102.0)]  # each at its own time
    assert time.time() == 105.5 and time.next_due is None


def test_the_run_clock_counts_from_its_epoch_and_never_goes_back() -> None:
    time = ManualTime(1000.0)
    clock = RunClock(990.0, time)
    assert clock.now() == 10.0
    clock.not_before(12.5)  # a resumed run recorded up to 12.5 s
    assert clock.now() == 12.5
    time.advance(5.0)
    assert clock.now() == 15.0
    fired: list[float] = []
    clock.at(14.0, lambda: fired.append(clock.now()))  # past: at once, on the next move
    clock.at(17.0, lambda: fired.append(clock.now()))
    time.advance(3.0)
    assert fired == [15.0, 17.0]
