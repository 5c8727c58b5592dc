"""Errors of the rig library (:mod:`bearing_sim.rig`)."""

from __future__ import annotations

__all__ = ['RigConfigError']


class RigConfigError(ValueError):
    """A field of the rig's configuration is invalid.

    Attributes
    ----------
    field : str
        The field, as :class:`~bearing_sim.rig.chain.RigConfig` names it (``'housing_damping'``,
        ``'gearbox'``), or ``'<sensor_id>.<StreamSpec field>'`` for a stream
        (``'triaxial.rate_hz'``), so a caller can name its own parameter for it.
    reason : str
        What is wrong and what is allowed, without the field name.
    """

    def __init__(self, field: str, reason: str):
        super().__init__(f'{field}: {reason}')
        self.field = field
        self.reason = reason
