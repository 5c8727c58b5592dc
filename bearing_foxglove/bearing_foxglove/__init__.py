"""Live view of the rig in Foxglove.

``foxglove_bridge`` (executable) serves the ROS graph over the Foxglove WebSocket
protocol; ``channels`` holds its pure rules (topic whitelist, QoS matching);
``share/bearing_foxglove/layouts/bearing_rig.json`` is a Foxglove layout for one rig.
"""
