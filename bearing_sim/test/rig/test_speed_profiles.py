"""Speed profiles against closed-form kinematics and the seed's test definitions."""
import math

import numpy as np
import pytest

from bearing_sim.rig.profiles import (
    SEED_FIRST_STAGE_RATIO,
    ProfileError,
    SpeedProfile,
    constant_profile,
    load_preset,
    load_profile_file,
    preset_names,
    ramp_profile,
    steps_profile,
)

RPM = 2 * math.pi / 60


@pytest.mark.parametrize('motor_rpm, shaft_rpm, seconds', [(250, 100, 36), (500, 200, 18),
                                                             (1000, 400, 9), (1500, 600, 6)])
def test_seed_constant_presets_give_the_seed_shaft_speeds_and_60_turns(motor_rpm, shaft_rpm,
                                                                       seconds):
    # Seed section 3: motor 250/500/1000/1500 rpm -> shaft 100/200/400/600 rpm;
    # 60 turns = test length.
    p = load_preset(f'seed_{shaft_rpm}rpm')
    shaft = p.scaled(1 / SEED_FIRST_STAGE_RATIO)
    assert float(p.speed(1.0)) == pytest.approx(motor_rpm * RPM, rel=1e-12)
    assert float(shaft.speed(3.0)) == pytest.approx(shaft_rpm * RPM, rel=1e-12)
    assert p.duration_s == seconds
    assert float(shaft.angle(seconds)) / (2 * math.pi) == pytest.approx(60.0, rel=1e-12)


def test_seed_ramp_preset_is_240_to_400_rpm_in_9_6_s():
    shaft = load_preset('seed_ramp').scaled(1 / SEED_FIRST_STAGE_RATIO)
    assert float(shaft.speed(0.0)) == pytest.approx(240 * RPM)
    assert float(shaft.speed(9.6)) == pytest.approx(400 * RPM)
    assert float(shaft.speed(4.8)) == pytest.approx(320 * RPM)
    a = (400 - 240) * RPM / 9.6
    assert float(shaft.acceleration(2.0)) == pytest.approx(a)
    # Angle = w0 t + a t^2 / 2 (constant acceleration), then constant speed after the ramp.
    for t in (1.0, 5.0, 9.6):
        assert float(shaft.angle(t)) == pytest.approx(240 * RPM * t + 0.5 * a * t * t, rel=1e-12)
    th96 = 240 * RPM * 9.6 + 0.5 * a * 9.6 ** 2
    assert float(shaft.angle(12.0)) == pytest.approx(th96 + 400 * RPM * 2.4, rel=1e-12)


def test_presets_are_listed():
    assert ({'seed_100rpm', 'seed_200rpm', 'seed_400rpm', 'seed_600rpm', 'seed_ramp'}
            <= set(preset_names()))
    with pytest.raises(ProfileError, match='seed_600rpm'):
        load_preset('seed_601rpm')


def test_tachometer_pulses_at_constant_speed_are_one_per_revolution():
    p = constant_profile(1500).scaled(0.4)           # 600 rpm = 10 rev/s
    k0, t = p.pulse_times(-1.0, 1.0)
    assert k0 == 0
    np.testing.assert_allclose(t, np.arange(11) * 0.1, atol=1e-12)
    k0, t = p.pulse_times(0.25, 0.55, pulses_per_revolution=4)   # 40 pulses/s
    assert k0 == 11                                   # pulse 11 at 0.275 s
    np.testing.assert_allclose(t, 0.275 + 0.025 * np.arange(12), atol=1e-12)   # 0.55 included


def test_tachometer_pulses_on_a_ramp_solve_the_quadratic_angle_law():
    p = ramp_profile(600, 1000, 9.6).scaled(0.4)
    k0, t = p.pulse_times(-1.0, 9.6)
    # Each pulse k is where angle = 2 pi k; and the count equals the turns done.
    np.testing.assert_allclose(p.angle(t), 2 * np.pi * np.arange(k0, k0 + t.size), rtol=0,
                               atol=1e-9)
    assert t.size == math.floor(float(p.angle(9.6)) / (2 * math.pi) + 1e-12) + 1
    # Consecutive intervals partition the pulses: no pulse lost or repeated at the edges.
    edges = np.arange(0, 9.61, 0.05)
    got = ([p.pulse_times(-1.0, edges[0])[1]]
           + [p.pulse_times(a, b)[1] for a, b in zip(edges, edges[1:])])
    np.testing.assert_allclose(np.concatenate(got), t, atol=1e-12)


def test_steps_hold_and_ramp_between():
    p = steps_profile([250, 500, 1000], step_duration_s=10.0, transition_s=1.0)
    assert float(p.speed(5.0)) == pytest.approx(250 * RPM)
    assert float(p.speed(10.5)) == pytest.approx(375 * RPM)
    assert float(p.speed(15.0)) == pytest.approx(500 * RPM)
    assert float(p.speed(100.0)) == pytest.approx(1000 * RPM)


def test_sequence_files_yaml_and_csv(tmp_path):
    y = tmp_path / 'p.yaml'
    y.write_text('motor_rpm:\n  - [0, 100]\n  - [2, 300]\n')
    c = tmp_path / 'p.csv'
    c.write_text('time_s,motor_rpm\n0,100\n2,300\n')
    for f in (y, c):
        p = load_profile_file(f)
        assert float(p.speed(1.0)) == pytest.approx(200 * RPM)
        assert float(p.angle(2.0)) == pytest.approx(200 * RPM * 2.0)   # mean speed x time


@pytest.mark.parametrize('t, w, match', [
    ((0.0, 1.0), (10.0, -1.0), 'negative'),
    ((0.0, 1.0), (10.0, float('nan')), 'finite'),
    ((0.0, 1.0, 1.0), (1.0, 2.0, 3.0), 'increase strictly'),
    ((), (), 'at least one knot'),
])
def test_invalid_profiles_are_rejected_with_the_reason(t, w, match):
    with pytest.raises(ProfileError, match=match):
        SpeedProfile(t, w)


def test_bad_files_name_the_problem(tmp_path):
    with pytest.raises(ProfileError, match='does not exist'):
        load_profile_file(tmp_path / 'nope.yaml')
    f = tmp_path / 'bad.csv'
    f.write_text('time_s,motor_rpm\n0,abc\n')
    with pytest.raises(ProfileError, match='row 1'):
        load_profile_file(f)
    g = tmp_path / 'neg.yaml'
    g.write_text('motor_rpm: [[0, -5]]\n')
    with pytest.raises(ProfileError, match='>= 0'):
        load_profile_file(g)



@pytest.mark.parametrize('profile', [
    # starts late, ramps up, holds, down
    SpeedProfile((0.5, 2.0, 4.0, 6.0), (10.0, 30.0, 30.0, 5.0)),
    SpeedProfile((0.0,), (20.0,)),                                  # one knot: constant
])
def test_scalar_state_equals_the_array_evaluation(profile):
    """speed_profile evaluates one time per message with ``state``; it must give what
    ``speed``/``acceleration``/``angle`` give, at knots, between them, before the first and after
    the last (exact equality: the same floating-point operations)."""
    t = np.concatenate([np.linspace(0.0, 7.0, 701), np.array(profile.t_s)])
    got = np.array([profile.state(x) for x in t])
    assert np.array_equal(got[:, 0], profile.speed(t))
    assert np.array_equal(got[:, 1], profile.acceleration(t))
    assert np.array_equal(got[:, 2], profile.angle(t))
