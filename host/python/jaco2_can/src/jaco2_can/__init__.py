"""python-can interface ``jaco2sim`` for the project's simulated CAN bus.

``can.Bus(interface="jaco2sim", channel="/tmp/jaco2.bus")`` opens the bus that
``build/bin/jaco2-bus /tmp/jaco2.bus`` serves (docs/simbus.md, "python-can").
The protocol's numbers and layouts are read from ``firmware/can/simbus_proto.h``
(:mod:`jaco2_can.proto`); the bus class is :class:`jaco2_can.simbus.Jaco2SimBus`.
"""
