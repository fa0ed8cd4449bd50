"""Test-only node: echoes one message type from ``in`` to ``out`` and serves one service type.

Parameters (declared with descriptors, like the project's nodes):
- ``message_type``: e.g. ``fowt_hil_msgs/msg/Inflow``; each message on ``in`` is echoed on ``out``.
- ``service_type``: e.g. ``fowt_hil_msgs/srv/SetMode``; served on ``srv``. The response copies every
  request field of the same name, sets ``success`` and puts the hex of the serialized request in
  ``message``, so the caller can check every request field that crossed DDS.
- ``label`` (string) and ``gain`` (double in [0, 10]): only for checking parameter files.
- ``ignore_sigint`` (bool): ignore SIGINT and SIGTERM (exercises the forced stop).
"""
import importlib
import signal

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.serialization import serialize_message


def import_type(name: str):
    package, kind, type_name = name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), type_name)


class EchoNode(Node):
    def __init__(self):
        super().__init__('echo_node')
        self.declare_parameter('message_type', '', ParameterDescriptor(description='type to echo'))
        self.declare_parameter('service_type', '', ParameterDescriptor(description='type to serve'))
        self.declare_parameter('label', '', ParameterDescriptor(description='free text'))
        self.declare_parameter('gain', 1.0, ParameterDescriptor(
            description='a bounded number',
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=10.0)]))
        self.declare_parameter('ignore_sigint', False, ParameterDescriptor(description='test aid'))
        msg_type = self.get_parameter('message_type').value
        srv_type = self.get_parameter('service_type').value
        if msg_type:
            cls = import_type(msg_type)
            self._pub = self.create_publisher(cls, 'out', 10)
            self.create_subscription(cls, 'in', self._pub.publish, 10)
        if srv_type:
            self._srv_cls = import_type(srv_type)
            self.create_service(self._srv_cls, 'srv', self._serve)

    def _serve(self, request, response):
        for field in response.get_fields_and_field_types():
            if hasattr(request, field):
                setattr(response, field, getattr(request, field))
        if hasattr(response, 'success'):
            response.success = True
        if hasattr(response, 'message'):
            response.message = serialize_message(request).hex()
        return response


def main():
    rclpy.init()
    node = EchoNode()
    if node.get_parameter('ignore_sigint').value:
        signal.signal(signal.SIGINT, lambda *_: None)
        signal.signal(signal.SIGTERM, lambda *_: None)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
