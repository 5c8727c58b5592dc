"""bearing_common.node: message type lookup and parameter error texts (rclpy, no node started)."""

import pytest


def test_import_message_type():
    from bearing_common.node import MessageTypeError, import_message_type
    from bearing_msgs.msg import AccelerometerBlock
    assert import_message_type('bearing_msgs/msg/AccelerometerBlock') is AccelerometerBlock
    with pytest.raises(MessageTypeError, match='not installed'):
        import_message_type('bearing_msgs/msg/Nope')
    with pytest.raises(MessageTypeError, match='pkg/msg/Type'):
        import_message_type('Nope')


def test_parameter_error_text_names_the_parameter():
    from rclpy.exceptions import InvalidParameterValueException

    from bearing_common.node import parameter_error_text
    exc = InvalidParameterValueException(
        'rate', 50.0, 'Parameter rate out of range Min: 0.1, Max: 20.0, value: 50.0')
    assert parameter_error_text(exc).startswith("parameter 'rate': Parameter rate out of range")


def test_parameter_error_text_for_an_empty_list_says_what_is_wrong():
    """`-p "accel_topics:=[]"`: rclpy leaves the parameter unset ('not initialized')."""
    from rclpy.exceptions import ParameterUninitializedException

    from bearing_common.node import parameter_error_text
    text = parameter_error_text(ParameterUninitializedException('accel_topics'))
    assert 'not initialized' not in text
    assert text.startswith("parameter 'accel_topics' has no value: an empty list ([]) has no type")
    assert '-p "accel_topics:=[a, b]"' in text


def test_parameter_error_text_for_a_wrong_type_names_the_fix():
    from rclpy.exceptions import InvalidParameterTypeException
    from rclpy.parameter import Parameter

    from bearing_common.node import parameter_error_text
    exc = InvalidParameterTypeException(Parameter('rate', value=2), Parameter.Type.DOUBLE)
    assert parameter_error_text(exc) == \
        "parameter 'rate' = '2' is of type integer; it must be double (write 2.0)"
    exc = InvalidParameterTypeException(Parameter('topics', value='a'),
                                        Parameter.Type.STRING_ARRAY)
    assert parameter_error_text(exc).endswith('must be string array (a list: -p "topics:=[a]")')


def test_argument_error_refuses_options_and_extra_arguments():
    from bearing_common.node import _argument_error
    assert _argument_error([], 0) is None
    assert _argument_error(['bag'], 1) is None
    assert "did you mean '--ros-args'?" in _argument_error(['--ros-arg', '-p', 'x:=1'], 0)
    assert "did you mean '--ros-args'?" in _argument_error(['bag', '-ros-args'], 1)
    assert 'unexpected argument(s) b c' in _argument_error(['a', 'b', 'c'], 1)
    assert 'takes no argument' in _argument_error(['a'], 0)


def _table():
    from bearing_common.node import Param
    return (Param('rate_hz', 10.0, 'publish rate [Hz]', 1.0, 100.0),
            Param('depth', 5, 'queue depth [messages]', 1, 50),
            Param('mode', 'a', 'mode: a or b', read_only=False, choices=('a', 'b')),
            Param('topics', [''], 'topics; empty = all'))


def _node(args, name='param_table_test'):
    import rclpy
    from rclpy.node import Node
    ctx = rclpy.Context()
    rclpy.init(args=['x', '--ros-args', *args], context=ctx)
    return ctx, Node(name, context=ctx)


def test_declare_all_gives_what_ros2_param_describe_shows():
    """The table is what a client sees: description, range, read-only flag, constraints."""
    from bearing_common.node import declare_all, defaults
    ctx, node = _node([])
    try:
        values = declare_all(node, _table())
        assert values == defaults(_table()) == {'rate_hz': 10.0, 'depth': 5, 'mode': 'a',
                                                'topics': ['']}
        rate, depth, mode = node.describe_parameters(['rate_hz', 'depth', 'mode'])
        assert rate.description == 'publish rate [Hz]' and rate.read_only
        assert ((rate.floating_point_range[0].from_value, rate.floating_point_range[0].to_value)
                == (1.0, 100.0))
        assert (depth.integer_range[0].from_value, depth.integer_range[0].to_value) == (1, 50)
        assert not mode.read_only and mode.additional_constraints == 'one of: a, b'
    finally:
        node.destroy_node()
        rclpy_shutdown(ctx)


@pytest.mark.parametrize('args,text', [
    (['-p', 'rate_hz:=500.0'], "parameter 'rate_hz' = 500.0 is not valid (allowed: 1.0 .. 100.0)"),
    (['-p', 'rate_hz:=5'],
     "parameter 'rate_hz' = '5' is of type integer; it must be double (write 5.0)"),
    (['-p', 'mode:=c'], "parameter 'mode' = 'c' is not one of a, b"),
    (['-p', 'defaults:=1'], None),
])
def test_declare_all_refuses_a_bad_value_naming_it(args, text):
    from bearing_common.node import ParameterError, declare_all
    ctx, node = _node(args)
    try:
        if text is None:                     # an unknown name is not declare_all's business
            declare_all(node, _table())
            return
        with pytest.raises(ParameterError) as info:
            declare_all(node, _table())
        assert str(info.value).startswith(text)
    finally:
        node.destroy_node()
        rclpy_shutdown(ctx)


def test_declare_all_takes_a_run_time_default():
    from bearing_common.node import declare_all
    ctx, node = _node([])
    try:
        assert declare_all(node, _table(), defaults={'mode': 'b'})['mode'] == 'b'
    finally:
        node.destroy_node()
        rclpy_shutdown(ctx)


def rclpy_shutdown(ctx):
    import rclpy
    rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize('offers,expected', [
    ([], ('reliable', 'volatile')),
    ([('reliable', 'volatile')], ('reliable', 'volatile')),
    ([('reliable', 'transient_local')], ('reliable', 'transient_local')),
    ([('reliable', 'transient_local'), ('best_effort', 'transient_local')],
     ('best_effort', 'transient_local')),
    ([('reliable', 'transient_local'), ('reliable', 'volatile')], ('reliable', 'volatile')),
    ([('system_default', 'system_default')], ('reliable', 'volatile')),
])
def test_matched_policies_match_every_offer(offers, expected):
    """A reliable request does not match a best-effort offer, a transient_local request does
    not match a volatile one: the match takes the weaker policy any publisher offers."""
    from bearing_common.node import matched_policies
    assert matched_policies({'reliability': r, 'durability': d} for r, d in offers) == expected


def test_match_offered_qos_reads_graph_profiles():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from bearing_common.node import match_offered_qos
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    q = match_offered_qos([latched, latched], 250)
    assert (q.depth, q.reliability, q.durability) == (250, ReliabilityPolicy.RELIABLE,
                                                      DurabilityPolicy.TRANSIENT_LOCAL)
    lossy = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    q = match_offered_qos([latched, lossy], 5)
    assert (q.reliability, q.durability) == (ReliabilityPolicy.BEST_EFFORT,
                                             DurabilityPolicy.VOLATILE)


def test_declare_all_refuses_an_empty_list_naming_the_fix():
    from bearing_common.node import ParameterError, declare_all
    ctx, node = _node(['-p', 'topics:=[]'])
    try:
        with pytest.raises(ParameterError, match="parameter 'topics' has no value: an empty list"):
            declare_all(node, _table())
    finally:
        node.destroy_node()
        rclpy_shutdown(ctx)
