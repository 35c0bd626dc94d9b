"""Errors a user can act on: the command line prints their message in one line and exits."""

from __future__ import annotations


class UserError(Exception):
    """Something outside the code is wrong (a value, a file, a cache entry): one line, no traceback."""

    exit_code = 1


class CacheDamaged(UserError):
    """A cache entry's file is missing or differs from its manifest."""

    exit_code = 3
