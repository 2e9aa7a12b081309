"""The latest value of something the screens show, and a stream of its changes."""

from __future__ import annotations

import asyncio
from typing import Generic, TypeVar

from pydantic import BaseModel

T = TypeVar("T", bound=BaseModel)


class Hub(Generic[T]):
    """The latest value and a stream of its changes; a slow reader skips to the latest.
    Its JSON is made once per version, however many readers send it."""

    def __init__(self, value: T) -> None:
        self._value = value
        self._version = 0
        self._changed = asyncio.Event()
        self._encoded: tuple[int, str] | None = None

    @property
    def value(self) -> T:
        return self._value

    def publish(self, value: T) -> None:
        self._value = value
        self._version += 1
        changed, self._changed = self._changed, asyncio.Event()
        changed.set()

    async def next_after(self, seen: int, timeout: float | None = None) -> tuple[int, T] | None:
        """The version and value newer than version ``seen``, waiting for one up to
        ``timeout`` seconds (None when none came)."""
        if self._version == seen:
            try:
                async with asyncio.timeout(timeout):
                    await self._changed.wait()
            except TimeoutError:
                return None
        return self._version, self._value

    def encoded(self) -> str:
        """The JSON of the latest value."""
        if self._encoded is None or self._encoded[0] != self._version:
            self._encoded = (self._version, self._value.model_dump_json())
        return self._encoded[1]
