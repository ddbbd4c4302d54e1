"""The one exception type for bad input.

Every public function of :mod:`tracking`, :mod:`simulate` and :mod:`compare`
raises :class:`InputError` when what it was given cannot be used. The message
is one line that names the parameter or file, the value received and the fix;
the command line prints it and exits with status 2, without a traceback.
"""


class InputError(ValueError):
    """Bad input: a value, file or option the toolkit cannot use.

    Subclasses :class:`ValueError`, so ``except ValueError`` still catches it.
    """


class Note(UserWarning):
    """Something a user should know about a run that changes nothing they asked for.

    For example: a default snapshot time beyond a short ``duration_s`` was
    dropped. The command line prints it as one ``note:`` line.
    """
