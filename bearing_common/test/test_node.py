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
    exc = InvalidParameterTypeException(Parameter('topics', value='a'), Parameter.Type.STRING_ARRAY)
    assert parameter_error_text(exc).endswith('must be string array (a list: -p "topics:=[a]")')


def test_argument_error_refuses_options_and_extra_arguments():
    from bearing_common.node import _argument_error
    assert _argument_error([], 0) is None
    assert _argument_error(['bag'], 1) is None
    assert "did you mean '--ros-args'?" in _argument_error(['--ros-arg', '-p', 'x:=1'], 0)
    assert "did you mean '--ros-args'?" in _argument_error(['bag', '-ros-args'], 1)
    assert 'unexpected argument(s) b c' in _argument_error(['a', 'b', 'c'], 1)
    assert 'takes no argument' in _argument_error(['a'], 0)
