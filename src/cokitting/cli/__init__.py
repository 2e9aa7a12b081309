"""The `cokit` command: `app` lists every command and loads each one's module when it runs."""

from cokitting.cli.app import app
from cokitting.signals import stop_on_sigterm


def main() -> None:
    stop_on_sigterm()
    app()


__all__ = ["app", "main"]
