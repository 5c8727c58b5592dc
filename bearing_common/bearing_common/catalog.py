"""The bearing catalog and the kinematic fault frequencies of a rolling-element bearing.

The catalog (``bearings.yaml`` beside this module) is the single source of truth for bearing
geometry, material, lubricant and masses; the physics model in ``bearing_sim``, the
diagnostic node and the bag converters all read it through :func:`load_bearing`.

A *user catalog* (a YAML file of the same layout, given as ``extra_catalog`` or in the
environment variable ``BEARING_CATALOG``, several files separated by ``os.pathsep``) adds
entries or replaces built-in ones of the same name, without editing the installed package.
An entry needs only the kinematic fields (:data:`KINEMATIC_FIELDS`) for the diagnostics and
the converters; the physics model also needs the model fields (:data:`MODEL_FIELDS`) and
refuses an entry without them (:meth:`Bearing.require_model_fields`).

References
----------
T. A. Harris, M. N. Kotzalas, *Essential Concepts of Bearing Technology*, 5th ed.,
Taylor & Francis, 2006, ch. 1.
R. B. Randall, J. Antoni, "Rolling element bearing diagnostics -- A tutorial",
MSSP 25 (2011) 485-520, Eqs. (1)-(4).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, fields
from functools import lru_cache
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence, Tuple, Union

import yaml

from .errors import CatalogError

CATALOG_PATH = Path(__file__).with_name('bearings.yaml')
#: User catalog shipped with the package: bearings of public data sets (CWRU fan end
#: SKF 6203-2RS, IMS Rexnord ZA-2115), diagnostics-only; also the example of a user catalog.
DATASETS_CATALOG_PATH = Path(__file__).with_name('datasets.yaml')

FAULT_TYPES = ('BPFO', 'BPFI', 'BSF', 'FTF')

#: The health conditions of a bearing, the values of ``BearingHealth.CONDITION_*``
#: (bearing_msgs/msg/BearingHealth.msg; a test holds them equal): the simulation's
#: ``condition``, a fleet file's rig condition, a recording's label. Here rather than read from
#: the message so that the fleet launcher and the recording loaders need no ROS at import.
CONDITIONS = ('healthy', 'outer_race', 'inner_race', 'ball')

#: Environment variable naming user catalog file(s) (``os.pathsep``-separated), read by
#: :func:`load_bearing` and :func:`bearing_names` when no ``extra_catalog`` is given.
CATALOG_ENV = 'BEARING_CATALOG'

#: Fields every entry needs: what the kinematic fault frequencies depend on.
KINEMATIC_FIELDS = ('element_type', 'num_elements', 'element_diameter_m', 'pitch_diameter_m',
                    'contact_angle_rad')
#: Fields only the physics model needs (geometry of the contacts, masses, material, lubricant).
MODEL_FIELDS = ('inner_groove_radius_m', 'outer_groove_radius_m', 'radial_clearance_m', 'bore_m',
                'outer_diameter_m', 'width_m', 'inner_ring_mass_kg', 'outer_ring_mass_kg',
                'cage_mass_kg', 'cage_sheet_thickness_m', 'cage_bar_width_m', 'material',
                'lubricant')

PathLike = Union[str, os.PathLike]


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
    element_type: str            # 'ball' or 'roller'
    num_elements: int
    element_diameter_m: float
    pitch_diameter_m: float
    contact_angle_rad: float
    source: str = ''
    # model-only fields (None in a diagnostics-only entry)
    inner_groove_radius_m: Optional[float] = None
    outer_groove_radius_m: Optional[float] = None
    radial_clearance_m: Optional[float] = None
    bore_m: Optional[float] = None
    outer_diameter_m: Optional[float] = None
    width_m: Optional[float] = None
    inner_ring_mass_kg: Optional[float] = None
    outer_ring_mass_kg: Optional[float] = None
    cage_mass_kg: Optional[float] = None
    cage_sheet_thickness_m: Optional[float] = None    # pressed-steel cage: sheet thickness
    cage_bar_width_m: Optional[float] = None          # ... and width of the
                                                      # bars between the pockets
    material: Optional[Material] = None
    lubricant: Optional[Lubricant] = None
    notes: str = ''
    catalog: str = field(default='', compare=False)   # file the entry was read from

    @property
    def missing_model_fields(self) -> List[str]:
        """Model fields this entry lacks (empty for a full entry)."""
        return [f for f in MODEL_FIELDS if getattr(self, f) is None]

    def require_model_fields(self, user: str = 'the physics model') -> None:
        """Raise :class:`CatalogError` naming the missing model fields, if any.

        A diagnostics-only entry (kinematic fields only) serves the diagnostics and the
        converters; ``user`` (e.g. the model) needs the rest.
        """
        missing = self.missing_model_fields
        if missing:
            raise CatalogError(f'bearing {self.name!r} (catalog {self.catalog}) is a '
                               f'diagnostics-only entry: {user} also needs {", ".join(missing)}; '
                               'add them to the entry (see '
                               'bearing_common/bearing_common/bearings.yaml for a full one)')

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

        Inner ring rotating, outer ring fixed, no slip (Harris & Kotzalas ch. 1). The same
        formulas hold for ball and roller bearings (Randall & Antoni 2011, Eqs. 1-4), with
        ``d`` the roller diameter and ``alpha`` the contact angle (0 for cylindrical rollers,
        the cone angle of a tapered roller's raceway contact).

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
        return CatalogError(f'bearing {b.name!r} (catalog {b.catalog}): {param} {why}')

    for f in fields(b):
        v = getattr(b, f.name)
        if isinstance(v, float) and not math.isfinite(v):
            raise bad(f.name, f'is {v!r}; give a finite number')
    if b.element_type not in ('ball', 'roller'):
        raise bad('element_type', f"is {b.element_type!r}; use 'ball' or 'roller'")
    if isinstance(b.num_elements, bool) or not isinstance(b.num_elements, int):
        raise bad('num_elements', f'is {b.num_elements!r}; give a whole number')
    if b.num_elements < 3:
        raise bad('num_elements', f'is {b.num_elements}; a bearing needs at least 3')
    if not (0.0 <= b.contact_angle_rad < math.pi / 2):
        raise bad('contact_angle_rad', f'is {b.contact_angle_rad}; it must be in [0, pi/2) rad '
                  '(radians, not degrees)')
    for name in ('element_diameter_m', 'pitch_diameter_m', 'inner_groove_radius_m',
                 'outer_groove_radius_m', 'inner_ring_mass_kg', 'outer_ring_mass_kg',
                 'cage_mass_kg', 'cage_sheet_thickness_m', 'cage_bar_width_m'):
        v = getattr(b, name)
        if v is not None and v <= 0:
            raise bad(name, f'is {v}; it must be > 0')
    if b.element_diameter_m >= b.pitch_diameter_m:
        raise bad('element_diameter_m', f'({b.element_diameter_m} m) must be smaller than '
                  f'pitch_diameter_m ({b.pitch_diameter_m} m)')
    if b.radial_clearance_m is not None and b.radial_clearance_m < 0:
        raise bad('radial_clearance_m', 'must be >= 0')
    grooves = (b.inner_groove_radius_m, b.outer_groove_radius_m)
    if (b.element_type == 'ball' and None not in grooves
        and min(grooves) < 0.5 * b.element_diameter_m):
        raise bad('groove radius', 'must be at least half the ball diameter (conformity >= 0.5)')
    spacing = math.pi * b.pitch_diameter_m / b.num_elements
    if spacing <= b.element_diameter_m:
        raise bad('num_elements', f'{b.num_elements} elements of {b.element_diameter_m} m do '
                  f'not fit on the pitch circle of {b.pitch_diameter_m} m')


@lru_cache(maxsize=None)
def _read(path: str, mtime_ns: int) -> dict:
    try:
        with open(path, 'r', encoding='utf-8') as f:
            cat = yaml.safe_load(f)
    except OSError as exc:
        raise CatalogError(f'catalog {path}: cannot read it ({exc.strerror}); check the path '
                           f'(parameter catalog_file or ${CATALOG_ENV})') from None
    except yaml.YAMLError as exc:
        raise CatalogError(f'catalog {path}: not valid YAML ({exc})') from None
    if not isinstance(cat, dict) or not isinstance(cat.get('bearings'), dict):
        raise CatalogError(f'catalog {path}: must be a YAML map with a map "bearings:" of entries '
                           '(and optionally "materials:", "lubricants:"); see docs/diagnostics.md')
    for key in ('materials', 'lubricants'):
        if not isinstance(cat.get(key) or {}, dict):
            raise CatalogError(f'catalog {path}: "{key}:" must be a map of names to properties')
    for name, e in cat['bearings'].items():
        if not isinstance(e, dict):
            raise CatalogError(f'catalog {path}: bearing {name!r} must be a map of fields')
    return cat


def _load_file(path: PathLike) -> dict:
    p = Path(path).expanduser()
    try:
        mtime = p.stat().st_mtime_ns
    except OSError:
        mtime = -1
    return _read(str(p), mtime)


def catalog_files(extra_catalog: Union[None, PathLike, Sequence[PathLike]] = None) -> List[Path]:
    """The user catalog files in force: ``extra_catalog`` (a path or a sequence of paths), else
    the paths in ``$BEARING_CATALOG`` (``os.pathsep``-separated; empty parts ignored)."""
    if extra_catalog is None:
        extra = [p for p in os.environ.get(CATALOG_ENV, '').split(os.pathsep) if p.strip()]
    elif isinstance(extra_catalog, (str, os.PathLike)):
        extra = [extra_catalog] if str(extra_catalog) else []
    else:
        extra = [p for p in extra_catalog if str(p)]
    return [Path(p).expanduser() for p in extra]


def _merged(path: Optional[PathLike],
            extra_catalog) -> Tuple[Dict[str, Tuple[dict, str]], dict, dict]:
    """(name -> (entry, file), materials, lubricants) of the base catalog and the user files,
    later files overriding earlier ones entry by entry."""
    entries: Dict[str, Tuple[dict, str]] = {}
    materials: dict = {}
    lubricants: dict = {}
    for f in [Path(path or CATALOG_PATH)] + catalog_files(extra_catalog):
        cat = _load_file(f)
        materials.update(cat.get('materials') or {})
        lubricants.update(cat.get('lubricants') or {})
        for name, e in cat['bearings'].items():
            entries[str(name)] = (e, str(f))
    return entries, materials, lubricants


def bearing_names(path: Optional[Path] = None, extra_catalog=None) -> list:
    """Names of the bearings in the catalog (and the user catalog files, see
    :func:`load_bearing`)."""
    return sorted(_merged(path, extra_catalog)[0])


def load_bearing(name: str, path: Optional[Path] = None, extra_catalog=None) -> Bearing:
    """Return the catalog entry ``name`` as a validated :class:`Bearing`.

    Parameters
    ----------
    name : str
        Entry name, e.g. ``'SKF_6205_2RS'``.
    path : path, optional
        Base catalog (default: the packaged ``bearings.yaml``).
    extra_catalog : path or sequence of paths, optional
        User catalog file(s) whose entries add to or replace the base catalog's (a later
        file wins). None: the files named in ``$BEARING_CATALOG``; ``''`` or ``[]``: none.
        This is what a node's ``catalog_file`` parameter passes.

    Raises
    ------
    CatalogError
        If the name is unknown (the message lists the valid names), a file cannot be read,
        or the entry lacks a kinematic field, has an unknown field, or describes an
        impossible bearing (the message names the file and the field).
    """
    entries, materials, lubricants = _merged(path, extra_catalog)
    if name not in entries:
        files = ', '.join(
            str(f) for f in [Path(path or CATALOG_PATH)] + catalog_files(extra_catalog))
        raise CatalogError(f'unknown bearing {name!r}; valid names: {", ".join(sorted(entries))} '
                           f'(catalog {files}; add an entry to a user catalog file, see '
                           'docs/diagnostics.md)')
    raw, where = entries[name]
    e = dict(raw)
    where_s = f'catalog {where}'
    try:
        # YAML 1.1 reads '2.08e11' (no sign in the exponent) as a string: coerce.
        material = e.pop('material', None)
        if material is not None:
            material = Material(**{k: float(v) for k, v in materials[material].items()})
        lubricant = e.pop('lubricant', None)
        if lubricant is not None:
            lubricant = Lubricant(**{k: float(v) for k, v in lubricants[lubricant].items()})
    except KeyError as exc:
        raise CatalogError(f'bearing {name!r} ({where_s}): material or lubricant {exc} is not in '
                           'the catalog') from None
    except (TypeError, ValueError) as exc:
        raise CatalogError(
            f'bearing {name!r} ({where_s}): bad material or lubricant ({exc})') from None
    known = {f.name for f in fields(Bearing)} - {'name', 'catalog'}
    required = [f for f in KINEMATIC_FIELDS]
    missing, unknown = [f for f in required if f not in e], sorted(set(e) - known)
    if missing or unknown:
        raise CatalogError(f'bearing {name!r}: '
                           + '; '.join(([f'missing {", ".join(missing)}'] if missing else [])
                                       + ([f'unknown field(s) {", ".join(unknown)}'] if unknown
                                          else []))
                           + f' ({where_s}; every entry needs: ' + ', '.join(KINEMATIC_FIELDS)
                           + '; the physics model also: ' + ', '.join(MODEL_FIELDS) + ')')
    float_fields = {f.name for f in fields(Bearing) if 'float' in str(f.type)}
    for k in list(e):
        if k in float_fields and e[k] is not None:
            try:
                e[k] = float(e[k])
            except (TypeError, ValueError):
                raise CatalogError(f'bearing {name!r} ({where_s}): {k} is {e[k]!r}; give a number '
                                   '(SI units)') from None
    for k in ('source', 'notes', 'element_type'):
        if k in e:
            e[k] = str(e[k])
    b = Bearing(name=name, material=material, lubricant=lubricant, catalog=where, **e)
    _validate(b)
    return b


def fault_orders(name: str, extra_catalog=None) -> Dict[str, float]:
    """Kinematic fault orders of catalog entry ``name`` (see :meth:`Bearing.fault_orders`)."""
    return load_bearing(name, extra_catalog=extra_catalog).fault_orders()


def entries_from(files: Iterable[PathLike]) -> List[str]:
    """Names of the entries defined in the given catalog files (e.g. to list a user file)."""
    out: List[str] = []
    for f in files:
        out.extend(str(n) for n in _load_file(f)['bearings'])
    return out
