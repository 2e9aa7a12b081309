"""The `cokit` command: `app` lists every command and loads each one's module when it runs."""

from cokitting.cli.app import app


def main() -> None:
    app()


__all__ = ["app", "main"]
