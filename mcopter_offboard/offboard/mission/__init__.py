"""The flight itself: the set-up handshake, the plan (reference segments), the safety checks,
the ground sequence, the control step, the safety reactions, the loop and the session.
"""
