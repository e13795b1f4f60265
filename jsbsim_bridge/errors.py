"""The one exception type the command line turns into a one-line error."""


class AfcsimError(Exception):
    """A user-facing failure: bad input, a model that does not load, a trim that fails.

    The message names the problem in one line; the command line prints it and exits
    non-zero without a traceback.
    """
