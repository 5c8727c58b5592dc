"""The bearing catalog and the kinematic fault frequencies of a rolling-element bearing.

The catalog (``bearings.yaml`` beside this module) is the single source of truth for bearing
geometry, material, lubricant and masses; the physics model in ``bearing_sim``, the
diagnostic node and the bag converters all read it through :func:`load_bearing`.

References
----------
T. A. Harris, M. N. Kotzalas, *Essential Concepts of Bearing Technology*, 5th ed.,
Taylor & Francis, 2006, ch. 1.
R. B. Randall, J. Antoni, "Rolling element bearing diagnostics -- A tutorial",
MSSP 25 (2011) 485-520, Eqs. (1)-(4).
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, fields
from functools import lru_cache
from pathlib import Path
from typing import Dict, Optional

import yaml

from .errors import CatalogError

CATALOG_PATH = Path(__file__).with_name('bearings.yaml')

FAULT_TYPES = ('BPFO', 'BPFI', 'BSF', 'FTF')


@dataclass(frozen=True)
class Material:
    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float


@dataclass(frozen=True)
class Lubricant:
    dynamic_viscosity_pa_s: float
    pressure_viscosity_pa_inv: float
    traction_mu_max: float
    traction_sr_knee: float


@dataclass(frozen=True)
class Bearing:
    """Geometry and properties of one catalog bearing (SI units)."""

    name: str
    source: str
    element_type: str            # 'ball' or 'roller'
    num_elements: int
    element_diameter_m: float
    pitch_diameter_m: float
    contact_angle_rad: float
    inner_groove_radius_m: float
    outer_groove_radius_m: float
    radial_clearance_m: float
    bore_m: float
    outer_diameter_m: float
    width_m: float
    inner_ring_mass_kg: float
    outer_ring_mass_kg: float
    cage_mass_kg: float
    cage_sheet_thickness_m: float    # pressed-steel cage: sheet thickness
    cage_bar_width_m: float          # ... and width of the bars between the pockets
    material: Material
    lubricant: Lubricant
    notes: str = ''

    @property
    def element_mass_kg(self) -> float:
        """Mass of one rolling element from its diameter and density [kg]."""
        d = self.element_diameter_m
        return self.material.density_kg_m3 * math.pi * d ** 3 / 6.0

    @property
    def inner_raceway_diameter_m(self) -> float:
        """Diameter of the inner raceway at the groove bottom [m]."""
        return self.pitch_diameter_m - self.element_diameter_m * math.cos(self.contact_angle_rad)

    @property
    def outer_raceway_diameter_m(self) -> float:
        """Diameter of the outer raceway at the groove bottom [m]."""
        return self.pitch_diameter_m + self.element_diameter_m * math.cos(self.contact_angle_rad)

    def fault_orders(self) -> Dict[str, float]:
        """Kinematic fault frequencies as multiples of the shaft frequency (orders).

        Inner ring rotating, outer ring fixed, no slip (Harris & Kotzalas ch. 1).

        Returns
        -------
        dict
            ``{'BPFO', 'BPFI', 'BSF', 'FTF'}`` -> order [cycles per shaft revolution].
            BSF is the ball spin frequency (one contact per spin revolution on one race).
        """
        z = self.num_elements
        gamma = self.element_diameter_m * math.cos(self.contact_angle_rad) / self.pitch_diameter_m
        return {
            'BPFO': z / 2.0 * (1.0 - gamma),
            'BPFI': z / 2.0 * (1.0 + gamma),
            'BSF': self.pitch_diameter_m / (2.0 * self.element_diameter_m) * (1.0 - gamma ** 2),
            'FTF': 0.5 * (1.0 - gamma),
        }

    def fault_frequencies_hz(self, shaft_hz: float) -> Dict[str, float]:
        """Kinematic fault frequencies [Hz] at shaft frequency ``shaft_hz`` [Hz] (seed Eq. 11)."""
        if not math.isfinite(shaft_hz) or shaft_hz < 0:
            raise ValueError(f'shaft frequency must be a finite number >= 0 Hz, got {shaft_hz!r}')
        return {k: v * shaft_hz for k, v in self.fault_orders().items()}


def bpfo_hz(bearing: Bearing, shaft_hz: float) -> float:
    """Ball pass frequency, outer race [Hz] at shaft frequency ``shaft_hz`` [Hz] (seed Eq. 11)."""
    return bearing.fault_frequencies_hz(shaft_hz)['BPFO']


def _validate(b: Bearing) -> None:
    def bad(param: str, why: str) -> CatalogError:
        return CatalogError(f'bearing {b.name!r}: {param} {why}')

    for f in fields(b):
        v = getattr(b, f.name)
        if isinstance(v, float) and not math.isfinite(v):
            raise bad(f.name, f'is {v!r}; give a finite number')
    if b.element_type not in ('ball', 'roller'):
        raise bad('element_type', f"is {b.element_type!r}; use 'ball' or 'roller'")
    if b.num_elements < 3:
        raise bad('num_elements', f'is {b.num_elements}; a bearing needs at least 3')
    for name in ('element_diameter_m', 'pitch_diameter_m', 'inner_groove_radius_m',
                 'outer_groove_radius_m', 'inner_ring_mass_kg', 'outer_ring_mass_kg',
                 'cage_mass_kg', 'cage_sheet_thickness_m', 'cage_bar_width_m'):
        if getattr(b, name) <= 0:
            raise bad(name, f'is {getattr(b, name)}; it must be > 0')
    if b.element_diameter_m >= b.pitch_diameter_m:
        raise bad('element_diameter_m', f'({b.element_diameter_m} m) must be smaller than '
                  f'pitch_diameter_m ({b.pitch_diameter_m} m)')
    if b.radial_clearance_m < 0:
        raise bad('radial_clearance_m', 'must be >= 0')
    if b.element_type == 'ball' and min(b.inner_groove_radius_m, b.outer_groove_radius_m) \
            < 0.5 * b.element_diameter_m:
        raise bad('groove radius', 'must be at least half the ball diameter (conformity >= 0.5)')
    spacing = math.pi * b.pitch_diameter_m / b.num_elements
    if spacing <= b.element_diameter_m:
        raise bad('num_elements', f'{b.num_elements} elements of {b.element_diameter_m} m do '
                  f'not fit on the pitch circle of {b.pitch_diameter_m} m')


@lru_cache(maxsize=None)
def _catalog(path: str) -> dict:
    with open(path, 'r', encoding='utf-8') as f:
        return yaml.safe_load(f)


def bearing_names(path: Optional[Path] = None) -> list:
    """Names of the bearings in the catalog."""
    return sorted(_catalog(str(path or CATALOG_PATH))['bearings'])


def load_bearing(name: str, path: Optional[Path] = None) -> Bearing:
    """Return the catalog entry ``name`` as a validated :class:`Bearing`.

    Raises
    ------
    CatalogError
        If the name is unknown (the message lists the valid names) or the entry
        describes an impossible bearing.
    """
    cat = _catalog(str(path or CATALOG_PATH))
    entries = cat['bearings']
    if name not in entries:
        raise CatalogError(f'unknown bearing {name!r}; valid names: {", ".join(sorted(entries))} '
                           f'(catalog {path or CATALOG_PATH})')
    e = dict(entries[name])
    try:
        # YAML 1.1 reads '2.08e11' (no sign in the exponent) as a string: coerce.
        material = Material(**{k: float(v) for k, v in cat['materials'][e.pop('material')].items()})
        lubricant = Lubricant(**{k: float(v) for k, v in
                                 cat['lubricants'][e.pop('lubricant')].items()})
    except KeyError as exc:
        raise CatalogError(f'bearing {name!r}: material or lubricant {exc} is not in the catalog') from None
    float_fields = {f.name for f in fields(Bearing) if f.type in ('float', float)}
    for k in list(e):
        if k in float_fields:
            e[k] = float(e[k])
    known = {f.name for f in fields(Bearing)}
    required = {f.name for f in fields(Bearing) if f.default is MISSING} - {'name', 'material', 'lubricant'}
    missing, unknown = sorted(required - set(e)), sorted(set(e) - known)
    if missing or unknown:
        raise CatalogError(f'bearing {name!r}: '
                           + '; '.join(([f'missing {", ".join(missing)}'] if missing else [])
                                       + ([f'unknown field(s) {", ".join(unknown)}'] if unknown else []))
                           + f' (catalog {path or CATALOG_PATH}; every entry needs: '
                           + ', '.join(sorted(required)) + ')')
    b = Bearing(name=name, material=material, lubricant=lubricant, **e)
    _validate(b)
    return b
