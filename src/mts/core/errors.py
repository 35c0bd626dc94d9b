"""Errors a user can act on: the command line prints their message in one line and exits."""

from __future__ import annotations

import errno


class UserError(Exception):
    """Something outside the code is wrong (a value, a file, a cache entry): one line, no traceback."""

    exit_code = 1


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
