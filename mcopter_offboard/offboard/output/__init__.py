"""What the flight sends: a controller setpoint as a MAVLink message (attitude, rates,
actuator outputs), the thrust model and hover-thrust estimate, and the setpoint stream.
"""
