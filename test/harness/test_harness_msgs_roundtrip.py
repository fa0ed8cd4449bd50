"""Every fowt_hil_msgs message and service crosses DDS between two processes intact."""
import random

import pytest
from fowt_test_utils import TEST_NODES, fill, spin_until
from rclpy.serialization import deserialize_message

from fowt_hil_msgs import msg as fmsg
from fowt_hil_msgs import srv as fsrv

MESSAGES = ['Inflow', 'RotorState', 'RigStatus', 'HilStatus', 'Probe', 'ProbeArray']
SERVICES = ['SetMode', 'ResetState']
@pytest.mark.graph
@pytest.mark.parametrize('name', MESSAGES)
def test_message_round_trip(name, launcher, ros_node):
    cls = getattr(fmsg, name)
    launcher.start(str(TEST_NODES / 'echo_node.py'), namespace='/rt',
                   params={'message_type': f'fowt_hil_msgs/msg/{name}'})
    launcher.wait_for_nodes(ros_node, [('echo_node', '/rt')])
    received = []
    ros_node.create_subscription(cls, '/rt/out', received.append, 10)
    pub = ros_node.create_publisher(cls, '/rt/in', 10)
    sent = fill(cls(), random.Random(name))
    assert sent != cls(), 'the filled message must differ from the default one'
    assert spin_until(ros_node, lambda: pub.get_subscription_count() > 0, 10.0)

    def publish_and_check():
        if not received:
            pub.publish(sent)
        return bool(received)
    assert spin_until(ros_node, publish_and_check, 10.0), f'no echo of {name}'
    assert received[0] == sent
    types = dict(ros_node.get_topic_names_and_types())
    assert types['/rt/out'] == [f'fowt_hil_msgs/msg/{name}']


@pytest.mark.graph
@pytest.mark.parametrize('name', SERVICES)
def test_service_round_trip(name, launcher, ros_node):
    cls = getattr(fsrv, name)
    launcher.start(str(TEST_NODES / 'echo_node.py'), namespace='/rt',
                   params={'service_type': f'fowt_hil_msgs/srv/{name}'})
    launcher.wait_for_nodes(ros_node, [('echo_node', '/rt')])
    client = ros_node.create_client(cls, '/rt/srv')
    assert client.wait_for_service(timeout_sec=10.0)
    request = fill(cls.Request(), random.Random(name))
    future = client.call_async(request)
    assert spin_until(ros_node, future.done, 10.0)
    response = future.result()
    assert response.success is True
    assert deserialize_message(bytes.fromhex(response.message), cls.Request) == request
    for field in response.get_fields_and_field_types():
        if hasattr(request, field):
            assert getattr(response, field) == getattr(request, field)
    services = dict(ros_node.get_service_names_and_types())
    assert services['/rt/srv'] == [f'fowt_hil_msgs/srv/{name}']
