"""Errors a user can act on: the command line prints their message in one line and exits."""

from __future__ import annotations

import errno
import sys
from typing import Callable


class UserError(Exception):
    """Something outside the code is wrong (a value, a file, a cache entry): one line, no traceback."""

    exit_code = 1


class ConfigError(UserError, ValueError):
    """A config value is of the wrong type, unknown, or outside its allowed range."""

    exit_code = 2


class CannotWrite(UserError):
    """The disk is full, a file-size or quota limit was hit, or a folder is read-only."""


DISK_ERRNOS = {errno.ENOSPC, errno.EFBIG, errno.EDQUOT, errno.EROFS, errno.EACCES}


def user_error_of(err: OSError) -> UserError | None:
    """The one-line form of a write failure the user can fix, or None for any other OSError."""
    if err.errno not in DISK_ERRNOS:
        return None
    where = f" {err.filename}" if err.filename else ""
    return CannotWrite(f"cannot write{where}: {err.strerror or err}; finished work is kept, free space "
                       "or fix the permissions and rerun to resume")


class CacheDamaged(UserError):
    """A cache entry's file is missing or differs from its manifest."""

    exit_code = 3


def one_line(err: BaseException) -> str:
    """The first line of an exception's message, short enough for a one-line error."""
    text = str(err).strip()
    return text.splitlines()[0][:200] if text else type(err).__name__


def exit_status_of(action: Callable[[], None]) -> int:
    """Run a command-line tool's `action`: 0, or the one-line message of the UserError that
    stopped it on stderr and its status."""
    try:
        action()
    except UserError as err:
        print(f"mts: {err}", file=sys.stderr)
        return err.exit_code
    return 0
