"""Errors of bearing_fleet."""


class FleetFileError(ValueError):
    """The fleet file is invalid; the message names the file, the rig and the field, and the
    fix."""
