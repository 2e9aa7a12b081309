"""The robot driver against the simulated controller over real sockets, faults included."""

from __future__ import annotations

import asyncio
from typing import Any

import pytest

from cokitting.cell.driver import DriverTiming, RobotDriver
from cokitting.cell.link import (
    ButtonPressed,
    FlangeMoved,
    LinkDown,
    LinkEvent,
    LinkUp,
    RobotAccepted,
    RobotBusyError,
    RobotDeclined,
    RobotFinished,
    RobotForgot,
    RobotHolding,
    RobotRefused,
)
from cokitting.cell.protocol import RobotState
from cokitting.cell.robot_sim import Reachable, RobotSimulator


async def next_of(driver: RobotDriver, *kinds: type[Any]) -> Any:
    """The next event of one of ``kinds``; position updates and others in between are skipped."""
    while True:
        event = await driver.events.get()
        if isinstance(event, kinds):
            return event


def drain(driver: RobotDriver) -> list[LinkEvent]:
    events = []
    while not driver.events.empty():
        events.append(driver.events.get_nowait())
    return events


async def connected(
    reachable: dict[str, Reachable], timing: DriverTiming, time_scale: float = 0.02
) -> tuple[RobotSimulator, RobotDriver]:
    sim = RobotSimulator(reachable, home_x=1.6, time_scale=time_scale, status_period=0.02)
    driver = RobotDriver(*await sim.start(), timing=timing)
    driver.start()
    assert isinstance(await next_of(driver, LinkUp), LinkUp)
    return sim, driver


async def shut(sim: RobotSimulator, driver: RobotDriver) -> None:
    await driver.close()
    await sim.close()


def test_picks_are_reported_from_accepted_to_finished(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing)
        for object_id in ("3", "28"):
            job = driver.pick(object_id)
            assert await next_of(driver, RobotAccepted) == RobotAccepted(job, object_id)
            with pytest.raises(RobotBusyError):
                driver.pick("12")
            finished = await next_of(driver, RobotFinished)
            assert finished == RobotFinished(job, object_id)
            assert driver.pending is None
        assert sim.picks_started == 2
        assert driver.stats.refused == 0
        await shut(sim, driver)

    run(scenario())


def test_positions_follow_the_flange(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing, time_scale=0.1)
        driver.pick("3")
        positions = []
        while not isinstance(event := await driver.events.get(), RobotFinished):
            if isinstance(event, FlangeMoved):
                positions.append(event.x)
        assert min(positions) < 1.0
        assert positions[0] == 1.6
        await shut(sim, driver)

    run(scenario())


def test_button_presses_become_events(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing)
        sim.press_button()
        assert await next_of(driver, ButtonPressed) == ButtonPressed(1)
        sim.press_button()
        assert await next_of(driver, ButtonPressed) == ButtonPressed(2)
        await shut(sim, driver)

    run(scenario())


def test_the_robot_disconnects_mid_pick(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing, time_scale=0.05)
        job = driver.pick("28")
        await next_of(driver, RobotAccepted)
        sim.drop_client()
        assert isinstance(await next_of(driver, LinkDown), LinkDown)
        await next_of(driver, LinkUp)
        assert await next_of(driver, RobotFinished) == RobotFinished(job, "28")
        assert sim.picks_started == 1  # the pick went on; it was not sent again
        assert sim.state == RobotState.DONE
        await shut(sim, driver)

    run(scenario())


def test_a_pick_asked_while_the_link_is_down_is_sent_when_it_comes_back(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6, time_scale=0.02, status_period=0.02)
        host, port = await sim.start()
        await sim.close()  # the controller is off
        driver = RobotDriver(host, port, timing=fast_timing)
        driver.start()
        job = driver.pick("12")
        await asyncio.sleep(0.1)
        assert not driver.connected
        sim = RobotSimulator(reachable, home_x=1.6, time_scale=0.02, status_period=0.02)
        await sim.start(host, port)  # ...and comes back
        await next_of(driver, LinkUp)
        assert await next_of(driver, RobotFinished) == RobotFinished(job, "12")
        assert sim.picks_started == 1
        await shut(sim, driver)

    run(scenario())


def test_a_controller_restarted_mid_pick_is_never_sent_the_pick_again(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    """It took the pick and forgot it: the robot may have made part of it, so whether the
    object is in the box is the supervisor's to say, and the pick is not made twice."""

    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing, time_scale=0.5)
        host, port = driver.host, driver.port
        job = driver.pick("3")
        await next_of(driver, RobotAccepted)
        await sim.close()  # the controller restarts mid-pick
        await next_of(driver, LinkDown)
        sim = RobotSimulator(reachable, home_x=1.6, time_scale=0.01, status_period=0.02)
        await sim.start(host, port)
        await next_of(driver, LinkUp)
        forgot = await next_of(driver, RobotForgot, RobotFinished, RobotRefused)
        assert isinstance(forgot, RobotForgot) and (forgot.job, forgot.object) == (job, "3")
        assert "restarted" in forgot.reason
        assert driver.pending is None
        await asyncio.sleep(0.2)
        assert sim.picks_started == 0  # never sent again
        assert driver.connected and driver.stats.connections == 2  # the link stays up
        again = driver.pick("12")  # and the next pick goes as usual
        assert again > job
        assert await next_of(driver, RobotFinished) == RobotFinished(again, "12")
        await shut(sim, driver)

    run(scenario())


def test_an_adopted_pick_the_restarted_controller_forgot_is_not_sent_again(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    """Both restarted: the coordinator (which knows from the store the pick was taken) and
    the controller (which knows nothing)."""

    async def scenario() -> None:
        for before_the_link in (True, False):  # the cell reaches the robot, then resumes
            sim = RobotSimulator(reachable, home_x=1.6, time_scale=0.02, status_period=0.02)
            driver = RobotDriver(*await sim.start(), timing=fast_timing)
            if before_the_link:
                driver.adopt(4, "28", accepted=True)
            driver.start()
            await next_of(driver, LinkUp)
            if not before_the_link:
                driver.adopt(4, "28", accepted=True)
            forgot = await next_of(driver, RobotForgot, RobotFinished)
            assert isinstance(forgot, RobotForgot) and forgot.job == 4
            assert sim.picks_started == 0
            await shut(sim, driver)

    run(scenario())


async def scripted_controller(
    sessions: list[dict[str, list[str]]],
) -> tuple[asyncio.Server, tuple[str, int], list[list[str]]]:
    """A controller that answers, on its n-th connection, each line it gets by the lines
    ``sessions[n]`` gives for that line's keyword (a keyword not given: no answer); the
    lines it got, per connection, are kept."""
    got: list[list[str]] = []

    async def serve(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        answers = sessions[min(len(got), len(sessions) - 1)]
        lines: list[str] = []
        got.append(lines)
        while line := (await reader.readline()).decode().strip():
            lines.append(line)
            for reply in answers.get(line.split(" ")[0], []):
                writer.write(reply.format(*line.split(" ")[1:]).encode() + b"\n")
            await writer.drain()
        writer.close()

    server = await asyncio.start_server(serve, "127.0.0.1", 0)
    return server, server.sockets[0].getsockname()[:2], got


def test_the_answer_to_a_resend_is_taken_like_any_answer(
    run: Any, fast_timing: DriverTiming
) -> None:
    """A PICK left unanswered brings the link down; the controller never took it (its job
    is lower, and it did not restart), so it is sent again, and its refusal then counts."""
    hello = ["HELLO 2 scripted", "STATUS DONE 3 12 1.6 0 5"]

    async def scenario() -> None:
        server, address, got = await scripted_controller(
            [
                {"HELLO": hello, "PING": ["PONG {0}"]},  # it never answers the PICK
                {"HELLO": hello, "PING": ["PONG {0}"], "PICK": ["REFUSED {0} UNKNOWN_OBJECT"]},
            ]
        )
        driver = RobotDriver(*address, timing=fast_timing)
        driver.start()
        await next_of(driver, LinkUp)
        job = driver.pick("28")
        down = await next_of(driver, LinkDown)
        assert "no answer to PICK" in down.reason
        await next_of(driver, LinkUp)
        refused = await next_of(driver, RobotRefused, RobotFinished, RobotForgot)
        assert refused == RobotRefused(job, "28", "UNKNOWN_OBJECT")
        assert f"PICK {job} 28" in got[1]  # the resend, with its job number
        assert driver.pending is None
        await driver.close()
        server.close()

    run(scenario())


def test_a_controller_of_version_1_is_spoken_to_in_version_1(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(
            reachable, home_x=1.6, time_scale=0.02, status_period=0.02, versions=(1,)
        )
        driver = RobotDriver(*await sim.start(), timing=fast_timing)
        driver.start()
        up = await next_of(driver, LinkUp)
        assert up.version == 1 and driver.version == 1 and not driver.holds
        job = driver.pick("12")
        assert await next_of(driver, RobotFinished) == RobotFinished(job, "12")
        assert sim.held == [] and driver.stats.refused == 0
        await shut(sim, driver)

    run(scenario())


def test_the_robot_holds_above_the_box_until_it_may_place(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing, time_scale=0.02)
        assert driver.version == 2 and driver.holds
        job = driver.pick("3", place=False)  # the box is not changed yet
        assert await next_of(driver, RobotHolding, RobotFinished) == RobotHolding(job, "3")
        assert sim.state == RobotState.HOLDING
        await asyncio.sleep(0.1)
        assert sim.state == RobotState.HOLDING and job not in sim.placed_at  # it waits
        driver.place()
        assert await next_of(driver, RobotFinished) == RobotFinished(job, "3")
        assert sim.held == [job] and job in sim.placed_at
        quick = driver.pick("12")  # the box is ready: no hold
        assert await next_of(driver, RobotFinished, RobotHolding) == RobotFinished(quick, "12")
        assert sim.held == [job]
        await shut(sim, driver)

    run(scenario())


def test_garbage_is_refused_and_changes_nothing(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing, time_scale=0.1)
        job = driver.pick("12")
        await next_of(driver, RobotAccepted)
        drain(driver)
        garbage = [
            "GARBAGE",
            "STATUS DONE 1 12 1.6 0 0 trailing",
            "STATUS DONE 77 12 1.6 0 0",  # a job never asked for
            "STATUS DONE 1 3 1.6 0 0",  # the wrong object for the job
            "ACCEPTED 9 12",  # no such pick pending
            "REFUSED 1 UNKNOWN_OBJECT",  # the pick was accepted already
            "HELLO 1 impostor",
            "\x00\x01\x02",
            "ÿ" * 300,
        ]
        for line in garbage:
            sim.send_raw(line)
        finished = await next_of(driver, RobotFinished, RobotRefused, LinkDown)
        assert finished == RobotFinished(job, "12")
        assert driver.stats.refused >= len(garbage)
        assert driver.stats.connections == 1  # garbage did not bring the link down
        assert sim.picks_started == 1
        await shut(sim, driver)

    run(scenario())


def test_a_controller_that_only_sends_garbage_is_silent(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing)
        sim.stop_answering()
        for _ in range(20):
            sim.send_raw("NOISE")
            await asyncio.sleep(0.03)
        assert isinstance(await next_of(driver, LinkDown), LinkDown)
        assert driver.stats.refused >= 1
        sim.resume_answering()
        await next_of(driver, LinkUp)
        await shut(sim, driver)

    run(scenario())


def test_a_controller_that_stops_answering_and_comes_back(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing, time_scale=0.05)
        job = driver.pick("3")
        await next_of(driver, RobotAccepted)
        sim.stop_answering()
        down = await next_of(driver, LinkDown)
        assert "no answer" in down.reason
        assert not driver.connected
        sim.resume_answering()
        await next_of(driver, LinkUp)
        assert await next_of(driver, RobotFinished) == RobotFinished(job, "3")
        assert sim.picks_started == 1
        await shut(sim, driver)

    run(scenario())


def test_an_unknown_object_is_refused_by_the_controller(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing)
        job = driver.pick("99")
        refused = await next_of(driver, RobotRefused, RobotAccepted)
        assert refused == RobotRefused(job, "99", "UNKNOWN_OBJECT")
        assert driver.pending is None
        assert sim.picks_started == 0
        await shut(sim, driver)

    run(scenario())


def test_a_pick_refused_as_busy_is_asked_again(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing, time_scale=0.05)
        other = RobotDriver(driver.host, driver.port, timing=fast_timing)
        other.start()  # another client takes the controller and starts a pick
        await next_of(other, LinkUp)
        other.pick("28")
        await next_of(other, RobotAccepted)
        await other.close()
        await next_of(driver, LinkDown)
        await next_of(driver, LinkUp)
        job = driver.pick("3")
        assert job > 1  # numbered after the controller's last job
        assert await next_of(driver, RobotFinished) == RobotFinished(job, "3")
        assert sim.picks_started == 2
        await shut(sim, driver)

    run(scenario())


def test_an_adopted_pick_is_followed_to_its_end(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, first = await connected(reachable, fast_timing, time_scale=0.05)
        job = first.pick("28")
        await next_of(first, RobotAccepted)
        await first.close()  # the coordinator stops mid-pick...
        second = RobotDriver(first.host, first.port, timing=fast_timing)
        second.adopt(job, "28")  # ...and its successor takes the pick over from the store
        second.start()
        assert await next_of(second, RobotFinished) == RobotFinished(job, "28")
        assert sim.picks_started == 1
        await shut(sim, second)

    run(scenario())


def test_a_pick_the_controller_moved_past_is_reported_lost(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6, time_scale=0.02, status_period=0.02)
        sim.job, sim.object, sim.state = 9, "3", RobotState.DONE  # someone else's job 9
        driver = RobotDriver(*await sim.start(), timing=fast_timing)
        driver.adopt(5, "28")  # sent as job 5 before a restart, never reported done
        driver.start()
        lost = await next_of(driver, RobotRefused, RobotFinished)
        assert isinstance(lost, RobotRefused) and lost.job == 5 and "past job 5" in lost.reason
        assert driver.pending is None
        assert sim.picks_started == 0  # nothing was sent again
        await shut(sim, driver)

    run(scenario())


def test_a_controller_that_reports_but_does_not_read_is_dropped(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    """Its status keeps coming, but the pick sent meanwhile is never read: the link is
    dropped for want of answers, and made again, which sends the pick again."""

    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing)
        sim.stop_reading()
        job = driver.pick("12")
        down = await next_of(driver, LinkDown)
        assert "no PONG" in down.reason or "no answer to PICK" in down.reason
        assert sim.picks_started == 0
        sim.resume_answering()
        await next_of(driver, LinkUp)
        assert await next_of(driver, RobotFinished) == RobotFinished(job, "12")
        assert sim.picks_started == 1
        await shut(sim, driver)

    run(scenario())


async def fake_controller(*lines: str) -> tuple[asyncio.Server, tuple[str, int]]:
    """A controller that writes ``lines`` as soon as a client connects, whatever it says."""

    async def serve(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        for line in lines:
            writer.write(line.encode() + b"\n")
        await writer.drain()
        await reader.read()  # until the client goes
        writer.close()

    server = await asyncio.start_server(serve, "127.0.0.1", 0)
    return server, server.sockets[0].getsockname()[:2]


def test_a_status_before_the_greeting_is_refused_and_the_handshake_goes_on(
    run: Any, fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        server, address = await fake_controller(
            "STATUS IDLE 0 - 1.6 0 0", "HELLO 2 eager", "STATUS IDLE 0 - 1.6 0 0"
        )
        driver = RobotDriver(*address, timing=fast_timing)
        driver.start()
        assert await next_of(driver, LinkUp) == LinkUp("eager", 2)
        assert driver.stats.refused == 1
        await driver.close()
        server.close()

    run(scenario())


def test_a_controller_of_another_version_says_why_the_link_is_not_up(
    run: Any, fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        server, address = await fake_controller("HELLO 3 future", "STATUS IDLE 0 - 1.6 0 0")
        driver = RobotDriver(*address, timing=fast_timing)
        driver.start()
        while "version" not in driver.stats.problem:
            await asyncio.sleep(0.01)
        assert "version 3, not 2 or 1" in driver.stats.problem
        assert not driver.connected and driver.stats.connections == 0
        await driver.close()
        server.close()

    run(scenario())


def test_an_adopted_pick_the_controller_never_got_is_sent(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    """The coordinator noted the job and was killed before the line went out."""

    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6, time_scale=0.02, status_period=0.02)
        driver = RobotDriver(*await sim.start(), timing=fast_timing)
        driver.adopt(1, "12")
        driver.start()
        assert await next_of(driver, RobotFinished) == RobotFinished(1, "12")
        assert sim.picks_started == 1
        await shut(sim, driver)

    run(scenario())


def test_an_old_pong_repeated_does_not_keep_the_link_alive(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    """A controller whose reader hangs while something repeats the first PONG: only the
    answer to the latest PING counts, so the link is dropped as not reading."""

    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing)
        await asyncio.sleep(3 * fast_timing.heartbeat)  # a few PINGs answered
        sim.stop_reading()
        down: LinkDown | None = None
        for _ in range(100):
            sim.send_raw("PONG 1")
            await asyncio.sleep(0.02)
            events = [e for e in drain(driver) if isinstance(e, LinkDown)]
            if events:
                down = events[0]
                break
        assert down is not None and "no PONG" in down.reason
        assert any("not the answer to the last PING" in r.reason for r in driver.stats.last_refused)
        sim.resume_answering()
        await next_of(driver, LinkUp)
        await shut(sim, driver)

    run(scenario())


def test_picks_refused_not_ready_are_said_and_asked_again(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing)
        sim.refuse_picks()  # the drives are off
        job = driver.pick("12")
        declined = await next_of(driver, RobotDeclined, RobotAccepted)
        assert declined == RobotDeclined(job, "12", "NOT_READY")
        while driver.stats.declined < 3:  # asked again, said once
            await asyncio.sleep(fast_timing.retry)
        assert driver.stats.declining == f"job {job} (12): NOT_READY"
        assert not [e for e in drain(driver) if isinstance(e, RobotDeclined)]
        sim.refuse_picks(None)
        assert await next_of(driver, RobotAccepted) == RobotAccepted(job, "12")
        assert driver.stats.declining == ""
        assert await next_of(driver, RobotFinished) == RobotFinished(job, "12")
        await shut(sim, driver)

    run(scenario())


def test_bad_lines_are_refused_by_field_and_counted(
    run: Any, reachable: dict[str, Reachable], fast_timing: DriverTiming
) -> None:
    async def scenario() -> None:
        sim, driver = await connected(reachable, fast_timing)
        before = driver.stats.refused
        lines = {
            "STATUS IDLE 0 - nan 0 0": "STATUS x:",
            "STATUS IDLE 0 - inf 0 0": "STATUS x:",
            "STATUS IDLE 0 - 1.6 0": "STATUS takes 6 field(s)",
            "STATUS IDLE 0 - 1.6 true 0": "STATUS button:",
            "ACCEPTED one 12": "ACCEPTED job:",
            "PONG " + "9" * 80: "PONG nonce:",
            "STATUS IDLE 0 - 1.6 0 0 " + "x" * 200: "longer than",
        }
        for line in lines:
            sim.send_raw(line)
        sim.send_raw("ÄÖÜ")  # sent as "???": not a message
        while driver.stats.refused < before + len(lines) + 1:
            await asyncio.sleep(0.01)
        reasons = [r.reason for r in driver.stats.last_refused][-len(lines) - 1 :]
        for expected, reason in zip(lines.values(), reasons, strict=False):
            assert reason.startswith(expected), (expected, reason)
        assert driver.connected and driver.stats.connections == 1
        await shut(sim, driver)

    run(scenario())
