"""The project's one error type for bad input."""


class GGFitError(ValueError):
    """Bad input: the message is one line meant for the user."""
