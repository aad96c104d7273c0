"""The base error of the project: every package's own error class derives from it."""


class AbsmcError(Exception):
    """A user-facing error: bad configuration, bad input data, a failed precondition.

    Command-line tools catch it and print its message on one line, without a traceback.
    """
