"""Compliance of a pressed-steel cage pocket.

Pure functions of geometry and material; no ROS, no state.

A pressed-steel ("ribbon") cage is two wavy steel strips riveted together between the
pockets. A ball pushing on a pocket face loads the ends of the two bars beside the pocket;
each bar is clamped at its rivet, half-way between two pockets, and bends as a cantilever.
Against a ball at light load this is far softer than the steel-on-steel Hertz contact of
the ball on the pocket face (about 7e6 N/m at 1 N for an 8 mm ball), so the two act in series.

References
----------
W. C. Young, R. G. Budynas, *Roark's Formulas for Stress and Strain*, 7th ed., McGraw-Hill,
2002, Table 8.1 case 1a (cantilever with an end load: k = 3 E I / L^3).
T. A. Harris, M. N. Kotzalas, *Essential Concepts of Bearing Technology*, 5th ed., 2006,
ch. 1 (pressed-steel ribbon cages).
"""

from __future__ import annotations

import math


def cage_bar_length(pitch_diameter_m: float, element_diameter_m: float,
                    num_elements: int) -> float:
    """Length of a cage bar between two neighbouring pockets on the pitch circle [m].

    ``pi d_m / Z - D``: the pitch spacing of the balls less one ball diameter.
    """
    s = math.pi * pitch_diameter_m / num_elements - element_diameter_m
    if s <= 0.0:
        raise ValueError(f'{num_elements} balls of {element_diameter_m} m leave no cage bar on '
                         f'a pitch circle of {pitch_diameter_m} m')
    return s


def cage_pocket_stiffness(youngs_modulus_pa: float, bar_width_m: float,
                          sheet_thickness_m: float, bar_length_m: float) -> float:
    """Linear stiffness of a ribbon-cage pocket face against the ball [N/m].

    Each of the two strips' bars is a cantilever of length ``L = bar_length / 2`` (clamped
    at the rivet in its middle) with an end load: ``3 E I / L^3``, ``I = w t^3 / 12``
    (bending about the axis along the width w, across the thickness t). The two strips
    carry the ball in parallel: ``k = E w t^3 / (2 L^3)``.

    Parameters
    ----------
    youngs_modulus_pa : float
        Young's modulus of the cage steel [Pa].
    bar_width_m : float
        Width of a bar (radial extent of the strip at the pitch circle) [m].
    sheet_thickness_m : float
        Thickness of the steel sheet [m].
    bar_length_m : float
        Bar length between two pockets (:func:`cage_bar_length`) [m].

    Returns
    -------
    float
        Stiffness [N/m].
    """
    for name, v in (('youngs_modulus_pa', youngs_modulus_pa), ('bar_width_m', bar_width_m),
                    ('sheet_thickness_m', sheet_thickness_m), ('bar_length_m', bar_length_m)):
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f'{name} must be a finite number > 0, got {v!r}')
    half = 0.5 * bar_length_m
    return youngs_modulus_pa * bar_width_m * sheet_thickness_m ** 3 / (2.0 * half ** 3)


def bearing_cage_pocket_stiffness(bearing) -> float:
    """:func:`cage_pocket_stiffness` of a catalog bearing (``bearing_common.catalog.Bearing``)
    [N/m]."""
    return cage_pocket_stiffness(
        bearing.material.youngs_modulus_pa, bearing.cage_bar_width_m,
        bearing.cage_sheet_thickness_m,
        cage_bar_length(bearing.pitch_diameter_m, bearing.element_diameter_m,
                        bearing.num_elements))
