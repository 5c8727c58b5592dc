"""The emulated bearing health: the simulation's run-time switchable parameters as a defect.

No ROS imports. A health state is the dict of :data:`HEALTH_PARAMS` (the simulation's
parameters of the same names); :func:`health_defect` turns it into the model's
:class:`~bearing_sim.model.Defect` (or None when healthy), :func:`updated_health` applies a
parameter change. Errors are ``ValueError`` naming the parameter.
"""

from __future__ import annotations

import math
from typing import Iterable, Optional, Tuple

from bearing_common.catalog import CONDITIONS

from .model import Defect

__all__ = ['HEALTH_PARAMS', 'health_defect', 'updated_health', 'health_text', 'defect_fields']

HEALTH_PARAMS = ('condition', 'defect_diameter_m', 'defect_depth_m', 'defect_width_m',
                 'defect_angle_rad', 'defect_track_offset_m')


def health_defect(h: dict, bearing) -> Optional[Defect]:
    """The model's defect of health state ``h`` on ``bearing`` (a catalog entry); None if healthy.

    Raises
    ------
    ValueError
        ``parameters condition/defect_*: ...`` (e.g. a spall deeper than the ring).
    """
    if h['condition'] == 'healthy':
        return None
    try:
        dfx = Defect(kind=h['condition'], diameter_m=h['defect_diameter_m'],
                     depth_m=h['defect_depth_m'],
                     width_m=h['defect_width_m'] or None, angle_rad=h['defect_angle_rad'],
                     track_offset_m=(h.get('defect_track_offset_m', 0.0)
                                     if h['condition'] == 'ball' else 0.0))
        dfx.check_fits(bearing)
    except ValueError as exc:
        raise ValueError(
            f'parameters condition/defect_*: {exc}'.replace('defect.', 'defect_')) from None
    return dfx


def updated_health(h: dict, changes: Iterable[Tuple[str, object]]) -> dict:
    """``h`` with the ``(name, value)`` changes of health parameters applied (others ignored).

    Raises
    ------
    ValueError
        An unknown condition or a non-finite number, naming the parameter.
    """
    new = dict(h)
    for name, value in changes:
        if name not in HEALTH_PARAMS:
            continue
        if name == 'condition' and value not in CONDITIONS:
            raise ValueError(f'condition {value!r} is not one of {", ".join(CONDITIONS)}')
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f'{name} must be a finite number')
        new[name] = value
    return new


def health_text(h: dict) -> str:
    """One line for the log: 'healthy' or 'outer_race spall 2 mm long, 0.2 mm deep'."""
    if h['condition'] == 'healthy':
        return 'healthy'
    off = h.get('defect_track_offset_m', 0.0) if h['condition'] == 'ball' else 0.0
    return (f'{h["condition"]} spall {h["defect_diameter_m"] * 1e3:.3g} mm long, '
            f'{h["defect_depth_m"] * 1e3:.3g} mm deep'
            + (f', {off * 1e3:.3g} mm off the rolling track' if off else ''))


def defect_fields(h: dict) -> dict:
    """The defect fields of bearing_msgs/BearingHealth for ``h`` (all 0 when healthy; width 0 =
    the diameter). A ball spall's ``defect_track_offset_m`` is not among them: the message keeps
    its definition, so bags recorded before stay playable; the node's parameter and the log's
    :func:`health_text` carry it."""
    if h['condition'] == 'healthy':
        return {'defect_diameter_m': 0.0, 'defect_depth_m': 0.0, 'defect_width_m': 0.0,
                'defect_angle_rad': 0.0}
    return {'defect_diameter_m': float(h['defect_diameter_m']),
            'defect_depth_m': float(h['defect_depth_m']),
            'defect_width_m': float(h['defect_width_m'] or h['defect_diameter_m']),
            'defect_angle_rad': float(h['defect_angle_rad'])}
