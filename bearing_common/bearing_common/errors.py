"""Errors of bearing_common: each message names the problem and the fix."""


class CatalogError(ValueError):
    """A bearing name or catalog entry is not valid."""


class ParameterError(ValueError):
    """A node parameter is invalid; the message names it, the value given and what is allowed.

    Raised while a node is constructed; :func:`bearing_common.node.run_node` turns it into
    a one-line fatal log and exit code 2.
    """
