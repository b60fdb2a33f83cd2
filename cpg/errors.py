"""Errors a user can fix; the CLI prints them as one line instead of a traceback."""


class UserError(Exception):
    """Bad input (file, value, option) described in one line that names the culprit."""
