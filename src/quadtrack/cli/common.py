"""What the commands of ``quadtrack`` share: the parser class and argument helpers."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from quadtrack.errors import ConfigurationError
from quadtrack.io import check_writable

if TYPE_CHECKING:
    from quadtrack.scenarios import Scenario


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit code 2.

    ``epilog_factory``, when set, makes the epilog when the help is printed: text that needs
    heavy imports to generate costs nothing to the commands that do not print it.
    """

    epilog_factory: Callable[[], str] | None = None

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def format_help(self) -> str:
        if self.epilog_factory is not None:
            self.epilog = self.epilog_factory()
        return super().format_help()


def writable_file(path: str, argument: str) -> None:
    """Refuse an output file whose folder cannot be written, before any work is done."""
    check_writable(Path(path).parent, f"{argument} {path}")


def progress_bar(total_label: str, quiet: bool, extra: str) -> Any:
    """A tqdm progress callback ``(done, total)`` on stderr, or None when quiet; tqdm comes
    with the ``extra`` the command needs."""
    if quiet:
        return None
    from quadtrack._extras import require

    tqdm = require("tqdm", extra).tqdm
    bar: list[Any] = []

    def update(done: int, total: int) -> None:
        if not bar:
            bar.append(tqdm(total=total, unit=total_label, file=sys.stderr, dynamic_ncols=True))
        bar[0].n = done
        bar[0].refresh()
        if done >= total:
            bar[0].close()

    return update


def split_names(text: str | None) -> list[str] | None:
    """A comma-separated list of names (empty items dropped), or None if not given."""
    return None if text is None else [n.strip() for n in text.split(",") if n.strip()]


def controller_names(text: str | None, scenario: Scenario) -> tuple[Scenario, tuple[str, ...]]:
    """The controllers of ``--controllers`` (the scenario's own if not given), each built in,
    the scenario's or a reference to the user's own, and the scenario knowing them."""
    names = split_names(text)
    if names is None:
        return scenario, scenario.controllers
    if not names:
        raise ConfigurationError("--controllers: give at least one controller name")
    return scenario.adopting(names)


def interrupted(what: str, where: Path) -> int:
    """Say on stderr that a resumable job was interrupted and what is kept; exit code 130."""
    print(
        f"quadtrack: interrupted; {what} are kept in {where.resolve()}; run the same command "
        "again to resume",
        file=sys.stderr,
    )
    return 130
