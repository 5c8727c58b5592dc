"""The launcher's discovery-server checks: which servers are remote, which interfaces run."""
from bearing_fleet.fleet import discovery_server_addresses, is_loopback, running_interfaces


def test_discovery_server_addresses():
    cases = [
        ('10.0.0.5:11811', ['10.0.0.5']),
        ('10.0.0.5', ['10.0.0.5']),
        # empty entry: server id 1 free
        ('10.0.0.5:11811;;10.0.0.6:11888', ['10.0.0.5', '10.0.0.6']),
        (' ;127.0.0.1:11811; ', ['127.0.0.1']),
        ('[fd00::5]:11811', ['fd00::5']),
        ('', []),
    ]
    for value, expected in cases:
        assert discovery_server_addresses(value) == expected, value


def test_is_loopback():
    assert is_loopback('127.0.0.1') and is_loopback('127.3.0.1') and is_loopback('::1')
    assert is_loopback('localhost')
    assert not is_loopback('10.254.0.1') and not is_loopback('fd00::5')


def _iface(root, name, operstate, flags):
    (root / name).mkdir()
    (root / name / 'operstate').write_text(operstate + '\n')
    (root / name / 'flags').write_text(flags + '\n')


def test_running_interfaces_skips_loopback_down_and_addressless(tmp_path):
    _iface(tmp_path, 'lo', 'unknown', '0x9')          # loopback: never announced
                                                      # to a remote server
    _iface(tmp_path, 'eth0', 'up', '0x1003')
    _iface(tmp_path, 'veth1', 'down', '0x1003')       # set up, but NO-CARRIER yet
    _iface(tmp_path, 'tap0', 'unknown', '0x1003')     # TAP with its reader attached
    _iface(tmp_path, 'eth1', 'up', '0x1003')          # running, no IPv4 address
    with_ipv4 = {'lo', 'eth0', 'veth1', 'tap0'}
    assert running_interfaces(str(tmp_path), has_ipv4=with_ipv4.__contains__) == ['eth0', 'tap0']
    assert running_interfaces(str(tmp_path / 'missing'), has_ipv4=with_ipv4.__contains__) == []
