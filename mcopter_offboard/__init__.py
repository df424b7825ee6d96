"""mcopter-offboard: multicopter offboard control in motor algebra G+(3,0,1).

Layers, each depending only on the ones before it:
``algebra`` <- ``model`` <- ``control`` <- ``offboard`` <- ``cli``.
``config`` (typed YAML schema) and ``frames`` (MAVLink NED/FRD <-> z-up) are leaf
modules shared with the simulator ``mcopter_sim``.
"""

__version__ = "0.1.0"
