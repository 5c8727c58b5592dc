"""A diagnostic node (use_sim_time) started at the same time as the player, as a user starts
them, analyses every window of a real bag (the player's wait_for_subscribers and match
settle, docs/bags.md "Player")."""
import pytest

from rigtest import ROOT, Collector, spin_until, spin_until_quiet, wait_matched

pytestmark = [pytest.mark.integration, pytest.mark.slow]
BAG = ROOT / 'bags' / 'cwru_OR007_6_0'
# The bag: 102 blocks of 1200 samples at 12 kHz from 949327183 s (the CWRU file's date); the
# node's default window (16384 samples, hop 4096: 27 windows) is laid from the first block
# it receives, so a node that lost the first blocks has fewer windows, starting later.
WINDOWS = 27
START_S = 949327183.0


@pytest.mark.parametrize('run', range(2))
def test_diag_started_with_the_player_analyses_every_window(rclpy_node, start_node, tmp_path,
                                                            run):
    """The demo's replay: recorder and diagnostic node (both use_sim_time) and the player
    started at once, the player waiting for both (wait_for_subscribers:=2); two runs.
    This test's subscription alone received only the last 12 and 11 of the 27 windows in 2
    of 8 runs, as it matched the new node's publisher late: hence the recorder as a
    second witness."""
    from bearing_msgs.msg import FaultDetection
    got = Collector()
    sub = rclpy_node.create_subscription(FaultDetection, '/fault_detection', got, 500)
    # The recorder, typed /fault_detection subscribed at start, is a second witness of the
    # node's windows: a window counts as lost only if neither it nor this test received it
    # (each of the two subscriptions can match the node late, as the node can the player).
    bag = tmp_path / 'out'
    rec = start_node('bearing_bag', 'recorder', '--ros-args', '-p', f'output:={bag}',
                     '-p', 'use_sim_time:=true',
                     '-p', "topic_types:=['/fault_detection:bearing_msgs/msg/FaultDetection']")
    diag = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'use_sim_time:=true',
                      '-p', 'bearing:=SKF_6205_2RS', '-p', "channels:=['drive_end']",
                      '-p', 'publish_spectra:=false')
    # this witness matched to the node before the player starts: at rate 5 the first two
    # windows are out 0.3 s after the first block, and on a loaded machine (a make test beside
    # make bench) neither witness had matched the node's new publisher by then, while the node
    # itself had analysed them (the windows received were laid from the bag's first block). The
    # node's own start against the player, which this test is about, is unchanged.
    assert wait_matched(rclpy_node, [sub], 60.0), diag.output()
    player = start_node('bearing_bag', 'player', '--ros-args', '-p', f'bag:={BAG}',
                        '-p', 'rate:=5.0', '-p', "topics:=['/accel/uniaxial', '/shaft_state']",
                        '-p', 'wait_for_subscribers:=2')
    assert spin_until(rclpy_node, lambda: not player.alive(), 90.0), player.output()
    assert player.proc.returncode == 0, player.output()
    assert diag.wait_for_output('stream ended', 30.0), diag.output()
    spin_until_quiet(rclpy_node, got)
    assert rec.stop() == 0, rec.output()
    from rclpy.serialization import deserialize_message

    from bearing_bag.reader import BagReader
    recorded = [deserialize_message(bytes(m.data), FaultDetection)
                for m in BagReader(bag).messages(['/fault_detection'])]
    stamp = lambda m: m.header.stamp.sec + m.header.stamp.nanosec * 1e-9   # noqa: E731
    here, there = {stamp(m) for m in got.msgs()}, {stamp(m) for m in recorded}
    stamps = sorted(here | there)
    print('windows', len(stamps), 'here', len(here), 'recorded', len(there), 'first',
          stamps[:1])
    print('\n'.join(line for line in player.output().splitlines() if 'subscription' in line))
    print('\n'.join(line for line in diag.output().splitlines() if 'matched' in line))
    assert len(stamps) == WINDOWS, (len(stamps), stamps[:3], diag.output()[-2000:])
    assert stamps[0] == pytest.approx(START_S, abs=1e-6)      # from the bag's first block
