"""Live view of the rig in Foxglove.

``foxglove_bridge`` (executable) serves the ROS graph over the Foxglove WebSocket
protocol (subprotocols ``foxglove.sdk.v1`` and ``foxglove.websocket.v1``); ``protocol`` is
its codec, ``server`` the WebSocket server with a send queue per client, ``report`` its
``/diagnostics`` status, ``channels`` its pure rules (topic whitelist, QoS matching);
``share/bearing_foxglove/layouts/bearing_rig.json`` is a Foxglove layout for one rig.
"""
