"""The error and the warning of parameter identification."""

class IdentificationError(ValueError):
    """The logs or the arguments cannot give an estimate; the message names the cause."""


class IdentificationWarning(UserWarning):
    """An estimate was computed but the data do not support it well (poor excitation, short logs)."""
