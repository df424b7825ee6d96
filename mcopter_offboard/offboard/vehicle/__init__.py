"""What the companion knows of the vehicle and how it asks it things: the autopilot's
personality (PX4 / ArduPilot), the vehicle view and commander, PX4 events and their
metadata, the state assembled from telemetry, and the running exchange of messages.
"""
