"""The simulated autopilot: what PX4 (or ArduPilot) does between MAVLink and the rotors.

Modules, from the rotors up (all in world ENU / body FLU, SI units; MAVLink frames are
converted at the endpoint with :mod:`mcopter_offboard.frames`):

- :mod:`.allocation`: PX4's control allocation (pseudo-inverse, normalisation,
  sequential desaturation) for the rotor layout of the config.
- :mod:`.rate_control`, :mod:`.attitude_control`, :mod:`.position_control`: PX4's
  cascade (rate PID, quaternion attitude P, position P / velocity PID), PX4 default gains.
- :mod:`.ardupilot_input`: ArduCopter's attitude target steered by its quaternion and
  body-rate inputs (``--firmware``).
- :mod:`.gains`: every loop's gains from the PX4 / ArduPilot parameters.
- :mod:`.cascade`: those loops composed with the motors (SIH's force lag, thrust curves,
  ArduPilot's spool-up): an :class:`~.cascade.Estimate` and a target -> rotor speeds; no
  modes. :mod:`.stage` makes it a stage of the simulate loop, flown in-process by
  ``mcopter-offboard simulate --output attitude|rates``.
- :mod:`.modes`: custom_mode encodings of PX4 and ArduPilot Copter.
- :mod:`.commander`: arming, modes, offboard signal, failsafes, land detection: the phase,
  and which target the cascade follows.
- :mod:`.autopilot`: commander + cascade composed: measured state + setpoints -> rotor
  speeds (what the MAVLink endpoint talks to).
"""
