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
    # shared/docs/domain.md: theory BPFO 100 rpm 5.954, 200 rpm 11.91, 400 rpm 23.82, 600 rpm 35.72 Hz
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
    with pytest.raises(CatalogError, match='missing cage_bar_width_m; unknown field.s. cage_web_m'):
        load_bearing('ER16K', path=p)
    cat['bearings']['ER16K']['cage_sheet_thickness_m'] = -1e-3
    cat['bearings']['ER16K']['cage_bar_width_m'] = 3e-3
    del cat['bearings']['ER16K']['cage_web_m']
    p.write_text(yaml.safe_dump(cat))
    with pytest.raises(CatalogError, match='cage_sheet_thickness_m'):
        load_bearing('ER16K', path=p)


def test_negative_or_nan_shaft_speed_is_rejected():
    b = load_bearing('ER16K')
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match='shaft frequency'):
            b.fault_frequencies_hz(bad)
