"""Errors of project4.datasets."""


class DatasetError(ValueError):
    """A log file that is missing fields or holds inconsistent data (the message names file and field)."""
