"""mcopter_sim: quadrotor plant simulator and MAVLink vehicle endpoint.

Independent of the controller: it uses plain rotation matrices / quaternions and numpy,
and depends only on ``mcopter_offboard.config`` (schema) and ``mcopter_offboard.frames``.
"""
