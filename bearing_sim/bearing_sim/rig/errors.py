"""Errors of the rig library (:mod:`bearing_sim.rig`)."""

from __future__ import annotations

__all__ = ['RigConfigError', 'RigFileError']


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


class RigFileError(ValueError):
    """A rig file (YAML, docs/rig_file.md) is missing, unreadable or has an invalid field.

    Attributes
    ----------
    source : str
        The file (or the rig name asked for).
    field : str
        Dotted path of the field in the file (``'paths[0].modes[1].damping_ratio'``), or ''
        for the file as a whole.
    reason : str
        What is wrong and how to fix it.
    """

    def __init__(self, source: str, field: str, reason: str):
        super().__init__(f'rig file {source}: ' + (f'{field}: ' if field else '') + reason)
        self.source = source
        self.field = field
        self.reason = reason
