"""Errors of the bridge."""


class BridgeError(RuntimeError):
    """The bridge cannot serve (e.g. the WebSocket port is taken); the message names the fix."""
