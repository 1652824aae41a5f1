"""Exceptions for bad user input.

Every error that a user's input (a file, a config value, a command-line option) can cause is an
:class:`InputError`. It is a :class:`ValueError`, so library users can catch either; the command
line prints its message without a traceback.
"""


class InputError(ValueError):
    """Bad user input: the message names the field, line or option and what is wrong."""
