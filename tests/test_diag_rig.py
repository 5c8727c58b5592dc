"""End to end on the emulated rig: speed_profile + simulation (fast /clock) + diagnostic.

All three run as separate processes with use_sim_time; the simulation owns /clock. An
outer-race spall at 600 rpm (motor 1500 rpm) must be reported as BPFO from the order
domain (shaft angle from shaft_state), with order spectra and order tracks published,
and /diagnostics must go STALE (sensor and shaft speed) once the stream ends (the /clock
stops with it, so the staleness is judged on the steady clock).
"""
import pytest

from rigtest import Collector, spin_until

pytestmark = pytest.mark.integration


def as_int(b):
    return b[0] if isinstance(b, (bytes, bytearray)) else int(b)


def test_rig_outer_race_fault_is_found_in_the_order_domain_and_stale_after_the_end(rclpy_node,
                                                                                   start_node):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    from bearing_msgs.msg import FaultDetection, OrderTrack, Spectrum
    faults, tracks, orders, diags = Collector(), Collector(), Collector(), Collector()
    rclpy_node.create_subscription(FaultDetection, 'fault_detection', faults, 500)
    rclpy_node.create_subscription(OrderTrack, 'order_track', tracks, 100)
    rclpy_node.create_subscription(Spectrum, 'order_spectrum', orders, 100)
    rclpy_node.create_subscription(DiagnosticArray, '/diagnostics', diags, 100)
    diag = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'use_sim_time:=true',
                      '-p', 'stale_timeout_s:=2.0', '-p', 'diagnostics_period_s:=0.5')
    assert diag.wait_for_output('diagnosing bearing ER16K', 30.0), diag.output()
    # The profile's first state waits for both of its consumers on speed_profile's side
    # (wait_for_subscribers) and the /clock that triggers it comes only once the diagnostic
    # node's side of the shaft_state match is complete: a volatile subscription drops what
    # comes before, and a diagnostic node that missed the states analysed its windows on the
    # vibration estimate (frequency domain), not on shaft_state (docs/rig.md).
    speed = start_node('bearing_sim', 'speed_profile', '--ros-args', '-p', 'use_sim_time:=true',
                       '-p', 'profile:=constant', '-p', 'motor_speed_rpm:=1500.0', '-p',
                       'wait_for_subscribers:=2')
    assert diag.wait_for_output('/shaft_state: matched 1', 60.0), diag.output()
    sim = start_node('bearing_sim', 'simulation', '--ros-args', '-p', 'fast_clock:=true',
                     '-p', 'condition:=outer_race', '-p', 'duration_s:=8.0',
                     '-p', 'start_after_subscribers:=1')
    def done():      # 6 detections, from both sensors (one stream's windows can be analysed first)
        bpfo = [m for m in faults.msgs() if m.fault_type == 'BPFO' and m.detected]
        return len(bpfo) >= 6 and {m.sensor_id for m in bpfo} == {'triaxial', 'uniaxial'}
    ok = spin_until(rclpy_node, done, 120.0)
    assert ok, (f'{len(faults)} detections\n--- diag:\n{diag.output()[-2000:]}\n--- '
                f'sim:\n{sim.output()[-2000:]}\n--- speed:\n{speed.output()[-1000:]}')
    msgs = faults.msgs()
    bpfo = [m for m in msgs if m.fault_type == 'BPFO' and m.detected]
    assert not any(m.detected for m in msgs if m.fault_type == 'BPFI')
    theory = 3.572 * 10.0                                 # ER16K BPFO multiple x 10 Hz shaft
    for m in bpfo:
        # from shaft_state
        assert m.shaft_speed_rad_s == pytest.approx(2 * 3.141592653589793 * 10.0, rel=2e-3)
        # the model's cage slips 1 %
        assert -3.0 < 100 * (m.measured_hz / theory - 1) < 0.5
    assert {m.sensor_id for m in bpfo} == {'triaxial', 'uniaxial'}
    assert spin_until(rclpy_node, lambda: len(orders) > 0 and len(tracks) > 0, 10.0)
    o = orders.msgs()[0]
    assert o.axis == Spectrum.AXIS_ORDER and o.kind == Spectrum.KIND_ORDER
    t = tracks.msgs()[-1]
    assert ('BPFO' in t.order_names
            and t.orders[t.order_names.index('BPFO')] == pytest.approx(3.572, rel=1e-3))

    def stale():                 # data and speed both stopped with the stream
        mine = [
            a for a in diags.msgs() if any(s.name == '/diagnostic: triaxial' for s in a.status)]
        for a in mine[-2:]:        # the diagnostic node's arrays (the
                                   # simulation publishes its own)
            st = {s.name: as_int(s.level) for s in a.status}
            if (st.get('/diagnostic: triaxial') == as_int(DiagnosticStatus.STALE)
                    and st.get('/diagnostic: shaft speed') == as_int(DiagnosticStatus.STALE)):
                return True
        return False
    assert spin_until(rclpy_node, stale, 30.0), [
        (s.name, s.message) for a in diags.msgs()[-1:] for s in a.status]
    # while the fault held, the sensor status was ERROR and the speed came from shaft_state
    seen = [(as_int(s.level), s.message, {kv.key: kv.value for kv in s.values})
            for a in diags.msgs() for s in a.status if s.name == '/diagnostic: triaxial']
    err = [v for lv, msg, v in seen if lv == as_int(DiagnosticStatus.ERROR)]
    # on failure: every triaxial status and BPFO detection in the order received, to find why
    t0 = diags.items[0][0]
    keys = ('data_age_s', 'window_start_s', 'speed_source')
    timeline = sorted([(t - t0, 'status', as_int(s.level), s.message,
                        [kv.value for kv in s.values if kv.key in keys])
                       for t,
                       a in diags.items for s in a.status if s.name == '/diagnostic: triaxial']
                      + [(t - t0, 'detection', m.sensor_id, m.channel_name, m.detected,
                          m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
                         for t, m in faults.items if m.fault_type == 'BPFO'],
                      key=lambda r: r[0])
    assert err and all(v.get('speed_source') == 'shaft_state'
                       and v.get('analysis_domain') == 'order'
                       for v in err), '\n'.join(f'{r[0]:7.2f} {r[1:]}' for r in timeline)
