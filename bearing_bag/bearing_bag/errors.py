"""Errors of the bag library."""


class BagError(Exception):
    """A bag cannot be written or read; the message names the file, the problem and the fix."""
