"""A throw-away PostgreSQL server for the tests of the store (and of the live cell on it),
when the machine has one installed: the ``postgres_url`` fixture (tests/conftest.py).

`make test` installs Debian's postgresql when it runs as root (as CI does). The server's
binaries are looked for on PATH, then in Debian's /usr/lib/postgresql/VERSION/bin. Where
PostgreSQL cannot be had, the test is skipped, saying why; under CI (``CI`` set) it fails
instead, so that CI never passes without testing the PostgreSQL path.
"""

from __future__ import annotations

import importlib.util
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import NoReturn

import pytest


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


#: Debian's PostgreSQL server binaries, one folder per major version.
DEBIAN_SERVERS = Path("/usr/lib/postgresql")
#: The user PostgreSQL runs as when the tests run as root (Debian's package creates it).
SERVER_USER = "postgres"


def _unavailable(reason: str) -> NoReturn:
    if os.environ.get("CI"):
        pytest.fail(f"CI must test the PostgreSQL store: {reason}")
    pytest.skip(reason)


def _server_binaries() -> tuple[str, str]:
    """``initdb`` and ``pg_ctl``: on PATH, else from Debian's newest installed server."""
    initdb, pg_ctl = shutil.which("initdb"), shutil.which("pg_ctl")
    if initdb is not None and pg_ctl is not None:
        return initdb, pg_ctl
    folders = [d for d in DEBIAN_SERVERS.glob("*/bin") if d.parent.name.isdigit()]
    for folder in sorted(folders, key=lambda d: int(d.parent.name), reverse=True):
        if (folder / "initdb").exists() and (folder / "pg_ctl").exists():
            return str(folder / "initdb"), str(folder / "pg_ctl")
    _unavailable("PostgreSQL (initdb, pg_ctl) is not installed: apt-get install postgresql")


def _as_server_user(command: list[str]) -> list[str]:
    """PostgreSQL refuses to run as root: run it as the ``postgres`` user then."""
    if os.geteuid() != 0:
        return command
    runuser = shutil.which("runuser")
    if runuser is None:
        _unavailable("running as root without runuser: cannot start PostgreSQL")
    try:
        pwd.getpwnam(SERVER_USER)
    except KeyError:
        _unavailable(f"running as root and there is no {SERVER_USER} user to run PostgreSQL as")
    return [runuser, "-u", SERVER_USER, "--", *command]


@pytest.fixture(scope="session")
def postgres_url() -> Iterator[str]:
    """The URL of a PostgreSQL server started for this test session."""
    if importlib.util.find_spec("psycopg") is None:  # the driver of the URL below
        _unavailable("the psycopg driver is not installed (the test extras have it)")
    initdb, pg_ctl = _server_binaries()
    root = Path(tempfile.mkdtemp(prefix="cokit-pg-"))
    root.chmod(0o777)
    data, sockets = root / "data", root / "sockets"
    sockets.mkdir()
    sockets.chmod(0o777)
    port = _free_port()
    try:
        subprocess.run(
            _as_server_user([initdb, "-D", str(data), "-U", "postgres", "--auth=trust"]),
            check=True,
            capture_output=True,
        )
        options = f"-c listen_addresses='' -k {sockets} -p {port}"
        subprocess.run(
            _as_server_user(
                [pg_ctl, "-D", str(data), "-o", options, "-w", "start", "-l", str(root / "log")]
            ),
            check=True,
            capture_output=True,
        )
    except (subprocess.CalledProcessError, OSError) as exc:
        shutil.rmtree(root, ignore_errors=True)
        detail = getattr(exc, "stderr", b"") or b""
        _unavailable(f"could not start PostgreSQL: {exc} {detail.decode(errors='replace')}")
    try:
        yield f"postgresql+psycopg://postgres@/postgres?host={sockets}&port={port}"
    finally:
        subprocess.run(
            _as_server_user([pg_ctl, "-D", str(data), "-m", "fast", "-w", "stop"]),
            check=False,
            capture_output=True,
        )
        shutil.rmtree(root, ignore_errors=True)
