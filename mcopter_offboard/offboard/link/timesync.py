"""Vehicle-to-companion clock offset from TIMESYNC round trips, and the age of a sample.

Protocol (MAVLink TIMESYNC, as PX4 implements it): a request carries ``tc1 = 0`` and
``ts1`` = the requester's time [ns]; the answer carries ``tc1`` = the responder's time [ns]
and the request's ``ts1`` unchanged. From an answer received at companion time ``t2``:
round trip ``rtt = t2 - ts1`` and offset ``vehicle - companion = tc1 - (ts1 + t2) / 2``.

The companion clock is ``time.monotonic()``. The estimate is the offset of the sample with
the smallest round trip in a sliding window (the one least disturbed by queueing). The
clocks are *synchronised* only when the window's offsets drift by less than
``max_skew`` (1e-3 s/s) and every offset of the window agrees with the estimate within
what its round trip allows (a measured offset is off by at most half its round trip, plus
``OFFSET_TOLERANCE_S``): a lockstep simulator, whose clock runs faster than the wall, or
slower while it waits for lost setpoints, never is, and then a sample's age is just the
time since its receipt. (The slope alone is not enough: a window that was real time for
7 s and then stalls still fits a small slope while its offset is already 0.1 s stale.)

It also keeps the last ``ROUND_TRIPS_KEPT`` round trips of its requests up to
``ROUND_TRIP_MAX_S`` (``round_trips_s``), the link-latency estimate's input
(:meth:`~..vehicle.exchange.Exchange.update_latency`): a slow round trip that is too noisy
for the clock offset (beyond ``max_rtt_s``) still says the link is slow.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass

import numpy as np

#: slack beyond half the round trips for two offsets of one clock pair to agree [s]
OFFSET_TOLERANCE_S = 1.0e-3


@dataclass(frozen=True, slots=True)
class TimesyncSample:
    """One round trip: companion time of the answer [s], round trip [s], offset [s]."""

    t_mono_s: float
    rtt_s: float
    offset_s: float


#: round trips kept for the link-latency estimate (2.5 s at 2 Hz)
ROUND_TRIPS_KEPT = 5
#: a longer round trip [s] is not counted in the latency estimate (an answer that late
#: is taken as lost)
ROUND_TRIP_MAX_S = 1.0


class Timesync:
    """Clock-offset estimator; ``offset_s`` = vehicle clock - companion monotonic [s]."""

    def __init__(self, window: int = 16, max_skew: float = 1.0e-3, max_rtt_s: float = 0.5) -> None:
        self._samples: deque[TimesyncSample] = deque(maxlen=window)
        self._pending: deque[int] = deque(maxlen=32)
        #: the last round trips of our requests [s] (module docstring), oldest first
        self.round_trips_s: deque[float] = deque(maxlen=ROUND_TRIPS_KEPT)
        self._max_skew = max_skew
        self._max_rtt_s = max_rtt_s
        self.offset_s: float | None = None
        self.rtt_s: float | None = None
        self.synced = False
        self.skew = float("nan")
        #: companion time of the newest round trip that found the clocks synchronised [s]:
        #: an age measured up to then is checked by it (None while not synchronised)
        self.checked_mono_s: float | None = None

    # -- protocol ---------------------------------------------------------------------------
    def request(self, now_mono_s: float | None = None) -> tuple[int, int]:
        """``(tc1, ts1)`` of a new request [ns]; remember ``ts1`` to recognise the answer."""
        now = time.monotonic() if now_mono_s is None else now_mono_s
        ts1 = int(now * 1.0e9)
        self._pending.append(ts1)
        return 0, ts1

    def on_timesync(self, tc1: int, ts1: int, now_mono_s: float) -> tuple[int, int] | None:
        """Handle a received TIMESYNC; returns the ``(tc1, ts1)`` answer to send, if any."""
        if tc1 == 0:
            return int(now_mono_s * 1.0e9), ts1  # the vehicle asks: answer with our clock
        if ts1 not in self._pending:
            return None  # an answer to somebody else's request
        self._pending.remove(ts1)
        rtt = now_mono_s - ts1 * 1.0e-9
        if 0.0 <= rtt <= ROUND_TRIP_MAX_S:
            self.round_trips_s.append(rtt)
        if not 0.0 <= rtt <= self._max_rtt_s:
            return None
        offset = tc1 * 1.0e-9 - 0.5 * (ts1 * 1.0e-9 + now_mono_s)
        self.add_sample(TimesyncSample(now_mono_s, rtt, offset))
        return None

    # -- estimate ---------------------------------------------------------------------------
    def add_sample(self, sample: TimesyncSample) -> None:
        """Add one round trip and update ``offset_s``, ``rtt_s``, ``skew``, ``synced``."""
        self._samples.append(sample)
        best = min(self._samples, key=lambda s: s.rtt_s)
        self.offset_s = best.offset_s
        self.rtt_s = best.rtt_s
        if len(self._samples) >= 3:
            t = np.array([s.t_mono_s for s in self._samples])
            o = np.array([s.offset_s for s in self._samples])
            span = t[-1] - t[0]
            self.skew = float(np.polyfit(t - t[0], o, 1)[0]) if span > 0 else float("inf")
            self.synced = abs(self.skew) <= self._max_skew and all(
                abs(s.offset_s - best.offset_s) <= 0.5 * (s.rtt_s + best.rtt_s) + OFFSET_TOLERANCE_S
                for s in self._samples
            )
        else:
            self.synced = False
        self.checked_mono_s = sample.t_mono_s if self.synced else None

    def vehicle_now_s(self, now_mono_s: float) -> float | None:
        """Estimated vehicle clock [s] at companion time ``now_mono_s``; None if unsynced."""
        if not self.synced or self.offset_s is None:
            return None
        return now_mono_s + self.offset_s

    def sample_age_s(self, now_mono_s: float, rx_mono_s: float, stamp_vehicle_s: float) -> float:
        """Age [s] of a state sample stamped ``stamp_vehicle_s`` and received at ``rx_mono_s``.

        At least the time since receipt; when the clocks are synchronised, the vehicle-clock
        age (which adds the vehicle's and the link's latency) if that is larger.
        """
        age = now_mono_s - rx_mono_s
        vehicle_now = self.vehicle_now_s(now_mono_s)
        if vehicle_now is not None:
            age = max(age, vehicle_now - stamp_vehicle_s)
        return age
