"""Where :class:`Phase` was imported from before offboard/ was grouped: bench/firmware_fleet.py
still imports it from here (not this change's file to edit). New code: :mod:`.phase`."""

from .phase import Phase

__all__ = ["Phase"]
