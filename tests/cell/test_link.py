"""The fake robot link behaves as the protocol says a link does."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from cokitting.cell.driver import RobotDriver
from cokitting.cell.link import (
    FakeRobotLink,
    LinkDown,
    LinkUp,
    RobotAccepted,
    RobotBusyError,
    RobotFinished,
    RobotForgot,
    RobotHolding,
    RobotLink,
)


def drain(link: FakeRobotLink) -> list[object]:
    events = []
    while not link.events.empty():
        events.append(link.events.get_nowait())
    return events


def test_a_pick_goes_out_once_the_link_is_up_and_ends_when_told() -> None:
    link: RobotLink = FakeRobotLink(reachable=False)
    assert isinstance(link, FakeRobotLink)
    link.start()
    assert not link.connected and drain(link) == []
    assert link.next_job == 1
    job = link.pick("9")
    assert link.sent == [] and link.pending == (job, "9")  # waits for the link
    with pytest.raises(RobotBusyError):
        link.pick("3")
    link.reconnect()
    assert link.sent == [(1, "9")]
    link.accept()
    link.finish()
    assert drain(link) == [LinkUp("fake robot", 2), RobotAccepted(1, "9"), RobotFinished(1, "9")]
    assert link.pending is None and link.next_job == 2
    link.drop("cable")
    assert drain(link) == [LinkDown("cable")] and link.stats.problem == "link down: cable"


def test_ids_the_protocol_cannot_carry_and_adopted_picks() -> None:
    link = FakeRobotLink()
    with pytest.raises(ValueError, match="cannot be sent"):
        link.pick("no spaces")
    link.adopt(7, "12")
    assert link.next_job == 8 and link.adopted == [(7, "12")] and link.sent == []
    link.finish()  # an adopted pick had gone out before the restart
    assert drain(link) == [RobotFinished(7, "12")]
    with pytest.raises(RuntimeError, match="no pick has gone out"):
        link.accept()


def test_a_pick_sent_before_the_box_is_changed_holds_until_place() -> None:
    link = FakeRobotLink()
    link.start()
    assert link.holds and link.version == 2
    job = link.pick("9", place=False)
    assert link.placed == []  # no PLACE yet
    link.accept()
    link.hold()
    link.place()
    link.place()  # once is enough
    assert link.placed == [job]
    assert drain(link)[1:] == [RobotAccepted(job, "9"), RobotHolding(job, "9")]
    old = FakeRobotLink(holds=False)
    old.start()
    assert not old.holds and old.version == 1


def test_a_restarted_controller_forgets_the_pick_it_took_not_one_it_never_got() -> None:
    link = FakeRobotLink()
    link.start()
    job = link.pick("9")
    link.accept()
    drain(link)
    link.restart()
    assert drain(link) == [
        LinkDown("controller restarted"),
        LinkUp("fake robot", 2),
        RobotForgot(job, "9", "the controller restarted"),
    ]
    assert link.pending is None and link.sent == [(job, "9")]  # not sent again
    second = link.pick("3")
    link.restart()  # before it was taken: sent again
    assert link.sent == [(job, "9"), (second, "3"), (second, "3")]
    link.forget()
    assert link.pending is None


@pytest.mark.parametrize("make", [FakeRobotLink, lambda: RobotDriver("127.0.0.1", 1)])
def test_both_links_refuse_a_pick_in_the_same_words(make: Callable[[], RobotLink]) -> None:
    link = make()  # the driver is never started: its picks wait for a link
    job = link.pick("9")
    with pytest.raises(RobotBusyError, match=rf"^object 3: job {job} \(9\) has not finished$"):
        link.pick("3")
    with pytest.raises(RobotBusyError, match=rf"^job {job} \(9\) is already pending$"):
        link.adopt(7, "4")
    link.forget()
    with pytest.raises(ValueError, match="object id 'a b' cannot be sent to the robot"):
        link.pick("a b")
