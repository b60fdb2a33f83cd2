"""Errors a user can fix; the CLI prints them as one line instead of a traceback.

`UserError`: bad input (a file's content, a value, a failing run): exit status 1.
`UsageError`: a bad command line (an option's value, contradicting options): exit status 2,
as argparse uses for its own usage errors.
"""

from __future__ import annotations


class UserError(Exception):
    """Bad input (file, value, option) described in one line that names the culprit."""


class UsageError(UserError):
    """A command-line option that cannot be used as given (the CLI exits with status 2)."""
