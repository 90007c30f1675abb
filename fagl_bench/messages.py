"""How a command's problems reach the user: a library error as one `error:` line and exit code 1,
the suite's own warnings (a skipped user object or plugin) as one `warning:` line each."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import wraps

import typer
from rich.markup import escape

from fagl_bench.errors import FaglError, SuiteWarning
from fagl_bench.render import err_console


def one_line_errors(command: Callable) -> Callable:
    """A library error ends the command with one `error:` line and exit code 1; a skipped user
    object or plugin is one `warning:` line."""

    @wraps(command)
    def wrapper(*args, **kwargs):
        with one_line_warnings():
            try:
                return command(*args, **kwargs)
            except FaglError as exc:
                err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
                raise typer.Exit(code=1) from None

    return wrapper


@contextmanager
def one_line_warnings() -> Iterator[None]:
    """The suite's own warnings as one `warning:` line each (others as Python shows them)."""
    show = warnings.showwarning

    def one_line(message, category, *rest, **kw):
        if not issubclass(category, SuiteWarning):
            return show(message, category, *rest, **kw)
        err_console.print(f"[yellow]warning:[/] {escape(str(message))}", highlight=False, soft_wrap=True)

    warnings.showwarning = one_line
    try:
        yield
    finally:
        warnings.showwarning = show
