"""Errors of the maps subpackage."""


class MapError(ValueError):
    """A map file or map description is unusable; the message names the file, the field and the value."""
