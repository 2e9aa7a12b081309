"""The controller simulator over a real socket, driven line by line as a PDL2 client would be."""

from __future__ import annotations

import asyncio
from typing import Any

from cokitting.cell.protocol import (
    Accepted,
    ControllerMessage,
    Error,
    Pong,
    Refusal,
    Refused,
    RobotState,
    Status,
    Welcome,
    parse_controller,
)
from cokitting.cell.robot_sim import Motion, Reachable, RobotSimulator


class RawClient:
    """A bare TCP client: writes lines, reads parsed replies."""

    def __init__(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self.reader, self.writer = reader, writer

    @classmethod
    async def connect(cls, address: tuple[str, int]) -> RawClient:
        return cls(*await asyncio.open_connection(*address))

    async def send(self, line: str) -> None:
        self.writer.write(line.encode() + b"\n")
        await self.writer.drain()

    async def receive(self) -> ControllerMessage:
        return parse_controller(await self.reader.readline())

    async def until(self, kind: type[Any], **fields: Any) -> Any:
        """The next reply of ``kind`` with these field values; other replies are skipped."""
        while True:
            message = await self.receive()
            if isinstance(message, kind) and all(
                getattr(message, k) == v for k, v in fields.items()
            ):
                return message

    async def hello(self, version: int = 1) -> Status:
        await self.send(f"HELLO {version}")
        welcome = await self.receive()
        assert isinstance(welcome, Welcome)
        assert welcome.version == version
        first = await self.receive()
        assert isinstance(first, Status)
        return first

    def close(self) -> None:
        self.writer.close()


def test_a_pick_from_idle_to_done(run: Any, reachable: dict[str, Reachable]) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6, time_scale=0.02, status_period=0.02)
        client = await RawClient.connect(await sim.start())
        first = await client.hello()
        assert (first.state, first.job, first.object, first.x) == (RobotState.IDLE, 0, "-", 1.6)
        await client.send("PICK 1 12")
        assert await client.until(Accepted) == Accepted(job=1, object="12")
        picking = await client.until(Status, state=RobotState.PICKING)
        assert (picking.job, picking.object) == (1, "12")
        seen_x = [picking.x]
        while (status := await client.until(Status)).state == RobotState.PICKING:
            seen_x.append(status.x)
        assert (status.state, status.job, status.object) == (RobotState.DONE, 1, "12")
        assert status.x == 1.6  # back home
        assert min(seen_x) >= 0.45 - 1e-9  # the flange went towards the object, not beyond
        assert min(seen_x) < 1.6
        await client.send("PING 41")
        assert await client.until(Pong) == Pong(nonce=41)
        client.close()
        await sim.close()

    run(scenario())


def test_picks_are_refused_when_busy_stale_or_unknown(
    run: Any, reachable: dict[str, Reachable]
) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6, time_scale=0.05)
        client = await RawClient.connect(await sim.start())
        await client.hello()
        await client.send("PICK 5 3")
        await client.until(Accepted, job=5)
        await client.send("PICK 6 12")
        assert await client.until(Refused) == Refused(job=6, reason=Refusal.BUSY)
        await client.send("PICK 5 3")  # a resend: accepted again, no second motion
        await client.until(Accepted, job=5)
        assert sim.picks_started == 1
        await client.until(Status, state=RobotState.DONE)
        await client.send("PICK 4 12")
        assert await client.until(Refused) == Refused(job=4, reason=Refusal.STALE_JOB)
        await client.send("PICK 6 99")
        assert await client.until(Refused) == Refused(job=6, reason=Refusal.UNKNOWN_OBJECT)
        assert sim.picks_started == 1
        client.close()
        await sim.close()

    run(scenario())


def test_bad_lines_get_an_error_and_move_nothing(run: Any, reachable: dict[str, Reachable]) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6)
        client = await RawClient.connect(await sim.start())
        await client.send("PICK 1 3")  # before HELLO
        assert await client.until(Error) == Error(reason="NO_HELLO")
        await client.hello()
        for line in ("PICK one 3", "pick 1 3", "PICK 1 3 extra", "x" * 5000):
            await client.send(line)
            assert await client.until(Error) == Error(reason="BAD_LINE")
        assert sim.picks_started == 0
        assert sim.state == RobotState.IDLE
        client.close()
        await sim.close()

    run(scenario())


def test_in_version_2_the_robot_holds_above_the_box_until_place(
    run: Any, reachable: dict[str, Reachable]
) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6, time_scale=0.02, status_period=0.02)
        client = await RawClient.connect(await sim.start())
        await client.hello(2)
        await client.send("PICK 1 12")
        assert await client.until(Accepted) == Accepted(job=1, object="12")
        holding = await client.until(Status, state=RobotState.HOLDING)
        assert (holding.job, holding.object, holding.x) == (1, "12", 1.6)  # at the box
        await client.send("PLACE 7")  # not its job: changes nothing
        await asyncio.sleep(0.1)
        assert sim.state == RobotState.HOLDING and sim.held == [1]
        await client.send("PLACE 1")
        done = await client.until(Status, state=RobotState.DONE)
        assert done.job == 1 and 1 in sim.placed_at
        await client.send("PICK 2 3")
        await client.send("PLACE 2")  # the box is ready when the pick goes: no hold
        await client.until(Status, state=RobotState.DONE, job=2)
        assert sim.held == [1]
        client.close()
        await sim.close()

    run(scenario())


def test_a_version_1_controller_refuses_place_and_never_holds(
    run: Any, reachable: dict[str, Reachable]
) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, 1.6, time_scale=0.02, status_period=0.02, versions=(1,))
        address = await sim.start()
        client = await RawClient.connect(address)
        await client.send("HELLO 2")
        assert await client.until(Error) == Error(reason="VERSION")
        client.close()
        client = await RawClient.connect(address)
        await client.hello(1)
        await client.send("PLACE 1")
        assert await client.until(Error) == Error(reason="BAD_LINE")
        await client.send("PICK 1 12")
        await client.until(Status, state=RobotState.DONE, job=1)
        assert sim.held == []
        client.close()
        await sim.close()

    run(scenario())


def test_another_version_is_turned_away(run: Any, reachable: dict[str, Reachable]) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6)
        client = await RawClient.connect(await sim.start())
        await client.send("HELLO 3")
        assert await client.until(Error) == Error(reason="VERSION")
        assert await client.reader.readline() == b""  # and the connection is closed
        await sim.close()

    run(scenario())


def test_the_button_counts_presses(run: Any, reachable: dict[str, Reachable]) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6, status_period=0.02)
        client = await RawClient.connect(await sim.start())
        await client.hello()
        sim.press_button()
        pressed = await client.until(Status, presses=1)
        assert pressed.button
        released = await client.until(Status, button=False)
        assert released.presses == 1
        client.close()
        await sim.close()

    run(scenario())


def test_a_new_client_replaces_the_old_one(run: Any, reachable: dict[str, Reachable]) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, home_x=1.6)
        address = await sim.start()
        old = await RawClient.connect(address)
        await old.hello()
        new = await RawClient.connect(address)
        await new.hello()
        while await old.reader.readline():  # the old connection is closed
            pass
        await new.send("PING 1")
        assert await new.until(Pong) == Pong(nonce=1)
        new.close()
        await sim.close()

    run(scenario())


def test_the_flange_reaches_the_object_then_comes_home() -> None:
    motion = Motion(job=1, object="3", start_x=1.6, x=0.2, home_x=1.6, started=10.0, duration=10)
    assert motion.position(10.0) == 1.6
    assert motion.position(14.5) == 0.2
    assert motion.position(15.0) == 0.2
    assert motion.position(20.0) == 1.6
    assert motion.position(25.0) == 1.6
    assert 0.2 < motion.position(12.0) < 1.6


def test_nothing_is_reported_before_the_greeting(run: Any, reachable: dict[str, Reachable]) -> None:
    async def scenario() -> None:
        sim = RobotSimulator(reachable, 1.6, status_period=0.02)
        address = await sim.start()
        sim.press_button()  # a change while no client is connected
        client = await RawClient.connect(address)
        try:
            await asyncio.wait_for(client.reader.readline(), 0.2)
            raise AssertionError("the controller spoke before HELLO")
        except TimeoutError:
            pass
        first = await client.hello()
        assert first.presses == 1
        client.close()
        await sim.close()

    run(scenario())
