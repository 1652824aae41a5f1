"""Exceptions for bad user input and for failed study attempts.

Every error that a user's input (a file, a config value, a command-line option) can cause is an
:class:`InputError`. It is a :class:`ValueError`, so library users can catch either; the command
line prints its message without a traceback (exit code 2). :class:`AttemptsFailed`: attempts of
a study raised; they are stored with their tracebacks and retried by the next run (exit code 1).
"""


class InputError(ValueError):
    """Bad user input: the message names the field, line or option and what is wrong."""


class AttemptsFailed(RuntimeError):
    """Some attempts of a study raised; their tracebacks are in the logs named by the message."""
