"""The MAVLink link: the non-blocking MAVLink 2 connection, its telemetry log (.tlog), and
the vehicle-to-companion clock offset (TIMESYNC). Knows nothing of vehicles or missions.
"""
