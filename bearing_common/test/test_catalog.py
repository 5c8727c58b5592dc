"""The catalog's kinematic fault frequencies against published multiples."""
import math

import pytest

from bearing_common.catalog import CatalogError, bearing_names, bpfo_hz, load_bearing


@pytest.mark.parametrize('name, published, rel', [
    # ER16K: shared/docs/domain.md (two independent sources), 3-4 significant digits.
    ('ER16K', {'BPFO': 3.572, 'BPFI': 5.428, 'FTF': 0.3969, 'BSF': 2.32}, 5e-4),
    # CWRU drive end SKF 6205-2RS JEM: CWRU Bearing Data Center.
    ('SKF_6205_2RS', {'BPFO': 3.5848, 'BPFI': 5.4152, 'FTF': 0.39828, 'BSF': 2.357}, 5e-4),
])
def test_fault_orders_match_published_multiples(name, published, rel):
    orders = load_bearing(name).fault_orders()
    for k, v in published.items():
        # BSF is published to 3-4 digits only (2.32 vs 2.3228): allow the rounding.
        tol = max(rel, 0.5 * 10 ** -(len(str(v).split('.')[1])) / v)
        assert orders[k] == pytest.approx(v, rel=tol), k


def test_mfpt_lines_at_25_hz_match_the_data_set_documentation():
    f = load_bearing('MFPT_NICE').fault_frequencies_hz(25.0)
    assert f['BPFO'] == pytest.approx(81.125, rel=1e-3)
    assert f['BPFI'] == pytest.approx(118.875, rel=1e-3)


def test_seed_theory_bpfo_at_the_test_speeds():
    # shared/docs/domain.md: theory BPFO 100 rpm 5.954,
    # 200 rpm 11.91, 400 rpm 23.82, 600 rpm 35.72 Hz
    b = load_bearing('ER16K')
    for rpm, hz in [(100, 5.954), (200, 11.91), (240, 14.29), (400, 23.82), (600, 35.72)]:
        assert bpfo_hz(b, rpm / 60.0) == pytest.approx(hz, abs=0.006)


def test_bpfo_plus_bpfi_is_z_times_shaft():
    for name in bearing_names():
        b = load_bearing(name)
        o = b.fault_orders()
        assert o['BPFO'] + o['BPFI'] == pytest.approx(b.num_elements)
        assert o['FTF'] * b.num_elements == pytest.approx(o['BPFO'])


def test_unknown_bearing_lists_valid_names():
    with pytest.raises(CatalogError) as e:
        load_bearing('6205')
    for n in bearing_names():
        assert n in str(e.value)


def test_impossible_geometry_is_rejected(tmp_path):
    import yaml

    from bearing_common.catalog import CATALOG_PATH
    cat = yaml.safe_load(CATALOG_PATH.read_text())
    cat['bearings']['ER16K']['element_diameter_m'] = 0.05   # larger than the pitch diameter
    p = tmp_path / 'bad.yaml'
    p.write_text(yaml.safe_dump(cat))
    with pytest.raises(CatalogError, match='element_diameter_m'):
        load_bearing('ER16K', path=p)


def test_missing_or_unknown_catalog_field_is_named(tmp_path):
    import yaml

    from bearing_common.catalog import CATALOG_PATH
    cat = yaml.safe_load(CATALOG_PATH.read_text())
    del cat['bearings']['ER16K']['cage_bar_width_m']          # e.g. a catalog of an older release
    cat['bearings']['ER16K']['cage_web_m'] = 1e-3              # a misspelt field
    p = tmp_path / 'old.yaml'
    p.write_text(yaml.safe_dump(cat))
    with pytest.raises(CatalogError, match=r'unknown field.s. cage_web_m \(catalog .*old.yaml'):
        load_bearing('ER16K', path=p)
    del cat['bearings']['ER16K']['cage_web_m']
    p.write_text(yaml.safe_dump(cat))
    # the entry still serves the diagnostics; the model is refused, naming the missing field
    b = load_bearing('ER16K', path=p)
    with pytest.raises(CatalogError, match='model also needs cage_bar_width_m'):
        b.require_model_fields('the model')
    cat['bearings']['ER16K']['cage_sheet_thickness_m'] = -1e-3
    cat['bearings']['ER16K']['cage_bar_width_m'] = 3e-3
    p.write_text(yaml.safe_dump(cat))
    with pytest.raises(CatalogError, match='cage_sheet_thickness_m'):
        load_bearing('ER16K', path=p)


def test_negative_or_nan_shaft_speed_is_rejected():
    b = load_bearing('ER16K')
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match='shaft frequency'):
            b.fault_frequencies_hz(bad)


# ---------------------------------------------------------------- user catalogs

KINEMATIC = {'element_type': 'ball', 'num_elements': 8, 'element_diameter_m': 6.74624e-3,
             'pitch_diameter_m': 28.4988e-3, 'contact_angle_rad': 0.0}


def _write(path, bearings, **extra):
    import yaml
    path.write_text(yaml.safe_dump({'bearings': bearings, **extra}))
    return path


@pytest.mark.parametrize('name, published, rel', [
    # CWRU fan end, 6203-2RS JEM SKF: the data center's published multiples. Its BSF (1.9875)
    # is 0.32 % below what its own geometry gives (1.9939): 0.5 % on BSF, 1e-4 elsewhere.
    ('SKF_6203_2RS', {'BPFO': 3.0530, 'BPFI': 4.9469, 'FTF': 0.3817, 'BSF': 1.9875},
     {'BPFO': 1e-4, 'BPFI': 1e-4, 'FTF': 1e-3, 'BSF': 5e-3}),
    # IMS Rexnord ZA-2115 (16 rollers, 15.17 deg taper) at 2000 rpm: BPFO 236.4, BPFI 296.9,
    # BSF 139.9 (2 x BSF 279.8), FTF 14.8 Hz (Qiu et al. 2006), 4 significant digits.
    ('Rexnord_ZA_2115', {'BPFO': 236.4 / (2000 / 60), 'BPFI': 296.9 / (2000 / 60),
                         'BSF': 139.9 / (2000 / 60), 'FTF': 14.8 / (2000 / 60)},
     {'BPFO': 3e-4, 'BPFI': 3e-4, 'BSF': 5e-4, 'FTF': 4e-3}),
])
def test_shipped_dataset_catalog_matches_published_frequencies(name, published, rel):
    from bearing_common.catalog import DATASETS_CATALOG_PATH
    b = load_bearing(name, extra_catalog=DATASETS_CATALOG_PATH)
    assert b.source and 'in' in b.source                 # the entry states its source
    o = b.fault_orders()
    for k, v in published.items():
        assert o[k] == pytest.approx(v, rel=rel[k]), k


def test_roller_bsf_without_contact_angle_is_the_ball_formula():
    """For rollers the spin frequency is (D / 2d)(1 - (d cos a / D)^2) x shaft, as for balls
    (Harris & Kotzalas ch. 1); with a = 0 it reduces to (D^2 - d^2) / (2 d D)."""
    from bearing_common.catalog import Bearing
    d, D = 0.01, 0.06
    b = Bearing('r', 'roller', 12, d, D, 0.0)
    assert b.fault_orders()['BSF'] == pytest.approx((D * D - d * d) / (2 * d * D), rel=1e-12)
    # the contact angle enters as d cos(a): a 60 deg taper halves the effective diameter ratio
    b60 = Bearing('r', 'roller', 12, d, D, math.pi / 3)
    g = 0.5 * d / D
    assert b60.fault_orders()['BPFO'] == pytest.approx(6 * (1 - g), rel=1e-12)
    assert b60.fault_orders()['BSF'] == pytest.approx(D / (2 * d) * (1 - g * g), rel=1e-12)


def test_user_catalog_adds_and_overrides_entries(tmp_path):
    p = _write(tmp_path / 'mine.yaml', {'FAN': dict(KINEMATIC),
                                       'ER16K': dict(KINEMATIC, num_elements=12)})
    assert 'FAN' in bearing_names(extra_catalog=p) and 'FAN' not in bearing_names(extra_catalog=[])
    b = load_bearing('FAN', extra_catalog=p)
    assert b.missing_model_fields and b.catalog == str(p)
    assert load_bearing('ER16K', extra_catalog=p).num_elements == 12     # overridden
    assert load_bearing('ER16K', extra_catalog=[]).num_elements == 9     # packaged entry


def test_environment_variable_names_the_user_catalog(tmp_path, monkeypatch):
    import os
    p1 = _write(tmp_path / 'a.yaml', {'FAN': dict(KINEMATIC)})
    p2 = _write(tmp_path / 'b.yaml', {'FAN': dict(KINEMATIC, num_elements=10)})
    monkeypatch.setenv('BEARING_CATALOG', f'{p1}{os.pathsep}{p2}')
    assert load_bearing('FAN').num_elements == 10                       # later file wins
    # explicit file beats the env
    assert load_bearing('FAN', extra_catalog=p1).num_elements == 8
    with pytest.raises(CatalogError, match='unknown bearing'):
        load_bearing('FAN', extra_catalog='')                            # '' = no user file


@pytest.mark.parametrize('change, match', [
    ({'num_elements': 2}, r'mine.yaml.*num_elements is 2'),
    ({'element_diameter_m': 0.05}, r'mine.yaml.*element_diameter_m .* must be smaller'),
    ({'contact_angle_rad': 15.0}, r'mine.yaml.*contact_angle_rad is 15.0.*not degrees'),
    ({'element_type': 'needle'}, r"mine.yaml.*element_type is 'needle'"),
    ({'pitch_diameter_m': 'wide'}, r"mine.yaml.*pitch_diameter_m is 'wide'; give a number"),
    ({'contact_angle_rad': None},
     r'missing contact_angle_rad .catalog .*mine.yaml; every entry needs'),
    ({'ball_count': 9}, r'unknown field.s. ball_count .catalog .*mine.yaml'),
])
def test_bad_user_entry_names_file_and_field(tmp_path, change, match):
    e = dict(KINEMATIC)
    for k, v in change.items():
        if v is None:
            del e[k]
        else:
            e[k] = v
    p = _write(tmp_path / 'mine.yaml', {'FAN': e})
    with pytest.raises(CatalogError, match=match):
        load_bearing('FAN', extra_catalog=p)


def test_unreadable_user_catalog_is_named(tmp_path):
    with pytest.raises(CatalogError,
                       match=r'nope.yaml: cannot read it.*catalog_file or \$BEARING_CATALOG'):
        load_bearing('ER16K', extra_catalog=tmp_path / 'nope.yaml')
    bad = tmp_path / 'list.yaml'
    bad.write_text('- ER16K\n')
    with pytest.raises(CatalogError, match='list.yaml: must be a YAML map with a map "bearings:"'):
        load_bearing('ER16K', extra_catalog=bad)


def test_model_refuses_a_diagnostics_only_entry_naming_the_missing_fields(tmp_path):
    from bearing_common.catalog import MODEL_FIELDS
    b = load_bearing('FAN', extra_catalog=_write(tmp_path / 'mine.yaml', {'FAN': dict(KINEMATIC)}))
    with pytest.raises(CatalogError) as e:
        b.require_model_fields('the physics model')
    msg = str(e.value)
    assert 'diagnostics-only' in msg and 'mine.yaml' in msg
    for f in MODEL_FIELDS:
        assert f in msg
    load_bearing('ER16K').require_model_fields()        # a full entry passes
