"""Bad input gives an error that names the parameter."""


import pytest

from bearing_common.catalog import CatalogError, load_bearing
from bearing_sim.model import BearingModel, Defect, ModelConfig


@pytest.mark.parametrize('kw,word', [
    (dict(radial_load_n=-1.0), 'radial_load_n'),
    (dict(radial_load_n=float('nan')), 'radial_load_n'),
    (dict(mode='fast'), 'mode'),
    (dict(output_rate_hz=0.0), 'output_rate_hz'),
    (dict(restitution=0.0), 'restitution'),
    (dict(seed=-3), 'seed'),
    (dict(max_step_s=float('inf')), 'max_step_s'),
    (dict(integrator='rk4'), 'integrator'),
    (dict(integrator=None), 'integrator'),
])
def test_bad_config_names_the_parameter(kw, word):
    with pytest.raises(ValueError, match=word):
        ModelConfig(**kw)


def test_unknown_bearing_lists_the_valid_names():
    with pytest.raises(ValueError) as exc:
        ModelConfig(bearing='6205')
    assert ('ER16K' in str(exc.value) and 'SKF_6205_2RS' in str(exc.value)
            and 'MFPT_NICE' in str(exc.value))


def test_ball_diameter_not_below_pitch_diameter_is_rejected(tmp_path):
    src = open(load_bearing.__globals__['CATALOG_PATH']).read()
    p = tmp_path / 'c.yaml'
    p.write_text(src.replace('pitch_diameter_m: 38.51e-3', 'pitch_diameter_m: 7.0e-3'))
    with pytest.raises(CatalogError, match='element_diameter_m'):
        load_bearing('ER16K', p)


@pytest.mark.parametrize('defect,word', [
    (Defect(kind='outer_race', diameter_m=20e-3), 'defect.diameter_m'),
    (Defect(kind='outer_race', width_m=30e-3), 'defect.width_m'),
    (Defect(kind='inner_race', depth_m=5e-3), 'defect.depth_m'),
    (Defect(kind='ball', diameter_m=13e-3), 'defect.diameter_m'),
])
def test_defect_larger_than_its_surface_is_rejected(defect, word):
    with pytest.raises(ValueError, match=word):
        ModelConfig(defect=defect)


def test_bad_defect_fields():
    with pytest.raises(ValueError, match='defect.kind'):
        Defect(kind='cage')
    with pytest.raises(ValueError, match='defect.diameter_m'):
        Defect(diameter_m=-1e-3)


@pytest.fixture(scope='module')
def model():
    return BearingModel(ModelConfig(mode='reduced', output_rate_hz=25600.0))


@pytest.mark.parametrize('t,w,word', [
    ([0.0, 1.0], [-1.0, 1.0], 'speed_rad_s'),
    ([0.0, 1.0], [float('nan'), 1.0], 'NaN'),
    ([0.0, 0.01], [1.0, 1.0], 'extend speed_t_s'),
    ([1.0, 0.0], [1.0, 1.0], 'strictly increasing'),
    ([0.0, 1.0], [1.0], 'same length'),
])
def test_bad_speed_knots(model, t, w, word):
    with pytest.raises(ValueError, match=word):
        model.advance(2560, t, w)
    assert model.sample_index == 0          # nothing advanced


def test_bad_sample_count(model):
    with pytest.raises(ValueError, match='n_samples'):
        model.advance(0, [0.0], [1.0])


def test_diagnostics_only_catalog_entry_is_refused_naming_the_missing_fields(tmp_path,
                                                                             monkeypatch):
    import yaml
    p = tmp_path / 'user.yaml'
    p.write_text(yaml.safe_dump({'bearings': {'FAN': {
        'element_type': 'ball', 'num_elements': 8, 'element_diameter_m': 6.7e-3,
        'pitch_diameter_m': 28.5e-3, 'contact_angle_rad': 0.0}}}))
    monkeypatch.setenv('BEARING_CATALOG', str(p))
    with pytest.raises(ValueError,
                       match=r"bearing: bearing 'FAN' .*user.yaml.* diagnostics-only entry: "
                                         r'the physics model also needs inner_groove_radius_m'):
        ModelConfig(bearing='FAN')


def test_a_bearing_loaded_from_a_user_catalog_is_the_one_the_model_runs(tmp_path):
    """The simulation node resolves ``bearing`` / ``catalog_file`` once and hands the model the
    loaded entry: a user entry with 11 smaller balls (else ER16K) runs at its own cage speed,
    (1 - cage_slip) x its kinematic FTF (reduced model), not at ER16K's (0.5 % apart)."""
    import numpy as np
    import yaml
    src = yaml.safe_load(open(load_bearing.__globals__['CATALOG_PATH']))
    entry = dict(src['bearings']['ER16K'], num_elements=11, element_diameter_m=6.0e-3)
    p = tmp_path / 'user.yaml'
    p.write_text(yaml.safe_dump({'bearings': {'ER16K_11': entry}}))
    user = load_bearing('ER16K_11', extra_catalog=p)
    er16k = load_bearing('ER16K', extra_catalog=[])
    ftf_user, ftf_er16k = user.fault_orders()['FTF'], er16k.fault_orders()['FTF']
    assert abs(ftf_user / ftf_er16k - 1) > 0.005          # the two are told apart
    cfg = ModelConfig(bearing=user, mode='reduced', cage_slip=0.01)
    assert cfg.bearing_data is user
    w = 2 * np.pi * 10.0
    blk = BearingModel(cfg).advance(2560, [0.0, 1.0], [w, w])
    assert np.mean(blk.states['cage_speed_rad_s']) == pytest.approx(0.99 * ftf_user * w, rel=1e-6)
