"""vtrack's exceptions (raised by the extension; defined here so that they print under their
own names and so that a ConfigError is also a ValueError)."""


class VtrackError(Exception):
    """Base of vtrack's errors."""


class ConfigError(VtrackError, ValueError):
    """Invalid input: a configuration (``.fields`` lists each bad field's path, value,
    allowed range and unit) or an option (``.option``, ``.value``, ``.allowed``)."""

    fields: list = []
    option = None
    value = None
    allowed = None


class DivergedError(VtrackError, RuntimeError):
    """The run diverged or could not be set up: the message gives the time, the state and a
    hint."""


for _cls in (VtrackError, ConfigError, DivergedError):
    _cls.__module__ = "vtrack"
del _cls
