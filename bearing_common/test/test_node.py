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
