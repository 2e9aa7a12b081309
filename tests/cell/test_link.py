"""The fake robot link behaves as the protocol says a link does."""

from __future__ import annotations

import pytest

from cokitting.cell.link import (
    FakeRobotLink,
    LinkDown,
    LinkUp,
    RobotAccepted,
    RobotBusyError,
    RobotFinished,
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
    assert drain(link) == [LinkUp("fake robot"), RobotAccepted(1, "9"), RobotFinished(1, "9")]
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
