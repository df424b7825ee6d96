"""Sub-commands of ``mcopter-offboard``; see :mod:`mcopter_offboard.cli`."""
