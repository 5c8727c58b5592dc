"""Errors of the bridge."""


class BridgeError(RuntimeError):
    """The bridge cannot serve (e.g. the WebSocket port is taken); the message names the fix."""


class ProtocolError(ValueError):
    """A client's frame is not valid Foxglove WebSocket protocol; the message says what is
    wrong."""
