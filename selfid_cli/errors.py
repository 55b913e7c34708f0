"""Error types shared by the edge layers.

``UserError`` is the one error type for mistakes a user can fix (a bad file, a missing session,
an unknown object). The CLI prints it as one line and exits with its ``exit_code`` (2; 1 for a
session file that cannot be written); nothing else is printed, no traceback.
"""

from __future__ import annotations


class UserError(Exception):
    """A mistake in the user's input. ``str(err)`` is the one line shown to the user."""

    exit_code = 2


class ConfigError(UserError):
    """A configuration, object, trajectory or experiment file is invalid.

    The message names the file, the line and the field: ``file:line: field: problem``.
    """

    def __init__(self, source: str, problem: str, *, line: int | None = None, field: str | None = None):
        self.source = source
        self.problem = problem
        self.line = line
        self.field = field
        where = source if line is None else f"{source}:{line}"
        what = problem if not field else f"{field}: {problem}"
        super().__init__(f"{where}: {what}")


class StorageError(UserError):
    """A session file could not be read or written (disk full, permissions, a damaged file): one
    line, exit code 1. The run it happened in is never recorded as finished."""

    exit_code = 1


class SetupError(UserError):
    """The plant could not be set up, a fault before any action (a servo that does not take its
    configuration): one line, exit code 1; no run was recorded."""

    exit_code = 1
