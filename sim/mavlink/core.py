"""The MAVLink vehicle as a step-driven value: bytes in, physics steps, frames out.

:class:`VehicleCore` owns the plant, the sensor model, the autopilot, the parameters and
the telemetry schedule, and knows nothing about sockets or wall-clock time: feed it
received bytes with :meth:`receive`, advance it with :meth:`step` / :meth:`advance`, and
collect the MAVLink 2 frames to send with :meth:`take_output`. The socket loop
(:mod:`.server`) decides when simulated time advances (real time or lockstep).

Order inside one physics step at time t: the autopilot computes the rotor command from
the state at t and the setpoints received so far; the plant integrates to t + dt; the
sensors are sampled at t + dt; the streams due at t + dt are sent; then STATUSTEXTs.

Who is obeyed, and how much work inbound traffic may cause (docs/mavlink_sim.md, "Sources"):

- sources: commands, setpoints and parameter requests are handled only from the systems
  of ``allow_sysids``, by default from the first system (other than ours and 0) whose
  valid frame arrives; frames of any other system are counted (SIM_ERR_SOURCE) and
  ignored. With ``signing_key`` every frame sent is signed and every frame received must
  be signed with it (unsigned, badly signed, replayed or unknown-id frames: SIM_ERR_SIGN).
- framing: one parser per source (UDP address); a datagram carries whole frames, so what
  a datagram leaves unfinished is dropped (SIM_ERR_TRUNC), never joined to the next one.
- bounded work: each source may send ``max(SOURCE_BYTES_PER_S, 256 B x SIM_CTRL_HZ)``
  bytes per simulated second (a burst of ``SOURCE_BURST_BYTES``); addresses that have
  not yet sent an obeyed frame share one such budget; beyond it datagrams are dropped
  unparsed (SIM_ERR_RATE). At most ``MESSAGES_PER_STEP`` messages are handled per
  physics step (``MESSAGE_BURST`` saved up); the rest are dropped (SIM_ERR_FLOOD).
- freshness: a setpoint that repeats one of the last ``DUPLICATE_WINDOW`` setpoints of
  its (system, component) - same message and content with a sequence number it already
  came with (a duplicated datagram), or the same content with the same non-zero time
  stamp (a re-send) - is a duplicate (SIM_ERR_DUP): it does not advance lockstep time; a
  copy of the newest setpoint still refreshes it (offboard-loss timer) and, in lockstep,
  sends the newest state again (the client re-sends because it lacks it); a copy of an older
  one is dropped. A client's fresh setpoints must therefore differ in content or stamp
  (fly stamps each fresh one at least 1 ms after the previous).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from mcopter_offboard.config import ScenarioConfig, VehicleConfig
from mcopter_offboard.config.scenario import whole_multiple  # lockstep: advance() rounds

from ..autopilot.autopilot import ACCEPTED, FAILED, Announcement, Autopilot, Estimate
from ..autopilot.firmware import ESTIMATE_ERRORS, EstimateError, estimator_period_s
from ..autopilot.modes import SimPersonality
from ..autopilot.params import (
    ParamSpec,
    ParamStore,
    ardupilot_specs,
    firmware_specs,
    px4_specs,
)
from ..plant import Plant
from ..sensors import KINDS, Measurement, SensorModel
from . import commands, decode
from .dialect import COMPONENT_ID, SYSTEM_ID, decoder, encoder, mavlink, reset_parser
from .events import EventLog, RequestEventMessage
from .params_proto import decode_value, param_value
from .streams import DEFAULT_RATES_HZ, ID_OF, NAME_OF, StreamScheduler
from .telemetry import GeoOrigin, Telemetry

M = mavlink
SETPOINT_TYPES = (
    "SET_ATTITUDE_TARGET",
    "SET_POSITION_TARGET_LOCAL_NED",
    "SET_ACTUATOR_CONTROL_TARGET",
)
#: The streams that carry the vehicle's state (re-sent in lockstep on a client's re-send).
STATE_STREAMS = frozenset({"ODOMETRY", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED"})
#: Limits of SIM_CTRL_HZ, the lockstep control rate [Hz].
CTRL_HZ_RANGE = (1.0, 5000.0)
#: Messages handled per physics step (the work bound of one tick), and the most saved up.
MESSAGES_PER_STEP = 8
MESSAGE_BURST = 512
#: Bytes one source may send per simulated second (at least; also 256 B per control
#: period of SIM_CTRL_HZ), and its burst (a whole UDP datagram fits).
SOURCE_BYTES_PER_S = 96_000.0
SOURCE_BYTES_PER_PERIOD = 256.0
SOURCE_BURST_BYTES = 65_536.0
#: Most sources with a parser (and a budget) of their own; beyond, the oldest is forgotten.
MAX_SOURCES = 64
#: Setpoints per (system, component) remembered to recognise re-sends and duplicates.
DUPLICATE_WINDOW = 8
#: The sensor kinds whose samples the estimator publishes (``--firmware``: at its rate).
ESTIMATED = ("position", "attitude")
#: ArduCopter streams no ODOMETRY (GCS_Common.cpp has no ap_message for it: --firmware).
ARDUPILOT_UNSTREAMED = frozenset({"ODOMETRY"})
#: ``--firmware`` AUTOPILOT_VERSION (flight_sw_version, flight_custom_version) of the builds
#: in ../shared/firmware: PX4 1.17.0 dev at 752ecd3d (17891328, as SIH reports; fly then
#: refuses SET_ACTUATOR_CONTROL_TARGET, which PX4 >= 1.14 ignores), ArduCopter 4.8.0-dev
#: at 64a9c787.
FIRMWARE_VERSIONS = {
    True: ((1 << 24) | (17 << 16), bytes.fromhex("752ecd3d1baddf7f")),
    False: ((4 << 24) | (8 << 16), bytes.fromhex("64a9c7877bcfd358")),
}


@dataclass
class Counters:
    """What the endpoint received and how it dealt with it (exposed as SIM_ERR_* params)."""

    frames: int = 0  # well-formed MAVLink frames
    crc: int = 0  # bad CRC (BAD_DATA)
    prefix: int = 0  # bytes that were not a frame (BAD_DATA "Bad prefix")
    truncated: int = 0  # datagrams ending in a partial frame
    malformed: int = 0  # other BAD_DATA (length, flags, signature)
    unknown: int = 0  # valid frames of message ids this dialect does not know
    wrong_target: int = 0  # commands / setpoints / params for another system or component
    nonfinite: int = 0  # setpoints with NaN / Inf in a used field (dropped)
    range: int = 0  # out-of-range values: dropped messages, clipped values, refused params
    ignored: int = 0  # well-formed setpoints with nothing to follow, or not listened to
    rejected: int = 0  # commands answered with a result other than ACCEPTED
    own: int = 0  # frames carrying our own system/component id (ignored)
    internal: int = 0  # exceptions while handling a message (should stay 0)
    setpoints: int = 0  # setpoints that advanced lockstep time
    source: int = 0  # frames from systems that are not obeyed (ignored)
    signature: int = 0  # unsigned, badly signed or replayed frames while signing is on
    rate: int = 0  # datagrams dropped unparsed: their source exceeded its byte rate
    flood: int = 0  # messages dropped: more than the per-step work bound
    duplicate: int = 0  # setpoints that repeated a recent one (no lockstep step)
    state_resends: int = 0  # lockstep: the newest state sent again on a client's re-send
    commands: int = 0
    sent: int = 0
    by_type: dict[str, int] = field(default_factory=dict)

    @property
    def bad_frames(self) -> int:
        return self.crc + self.prefix + self.truncated + self.malformed


@dataclass
class _Recent:
    """A recent setpoint of one source: message id, payload, the sequence numbers it came
    with."""

    mid: int
    payload: bytes
    seqs: set[int]


@dataclass
class _Budget:
    """A token bucket of bytes, refilled in simulated time."""

    tokens: float = SOURCE_BURST_BYTES
    t_s: float = 0.0

    def take(self, n: int, t_s: float, rate_per_s: float) -> bool:
        if t_s > self.t_s:
            self.tokens = min(SOURCE_BURST_BYTES, self.tokens + (t_s - self.t_s) * rate_per_s)
        self.t_s = max(self.t_s, t_s)
        if self.tokens < n:
            return False
        self.tokens -= n
        return True


class VehicleCore:
    """One simulated vehicle behind a MAVLink 2 endpoint (system 1, component 1)."""

    def __init__(
        self,
        vehicle: VehicleConfig,
        scenario: ScenarioConfig | None = None,
        *,
        personality: SimPersonality | str = SimPersonality.PX4,
        seed: int = 0,
        physics_rate_hz: float | None = None,
        control_rate_hz: float | None = None,
        origin: GeoOrigin | None = None,
        rate_loop_hz: float = 500.0,
        position_loop_hz: float = 100.0,
        params: dict[str, float] | None = None,
        allow_sysids: Iterable[int] | None = None,
        signing_key: bytes | None = None,
        firmware: bool = False,
    ) -> None:
        self.vehicle = vehicle
        #: the real firmware's behaviours (sim/autopilot/firmware.py, docs/mavlink_sim.md)
        self.firmware = firmware
        self.scenario = scenario
        self.personality = SimPersonality(personality)
        self.origin = origin or GeoOrigin()
        self.plant = Plant(vehicle, scenario, seed=seed, physics_rate_hz=physics_rate_hz)
        self.counters = Counters()
        self.lockstep = False
        self._init_sensors(scenario, seed)
        if control_rate_hz is None:
            control_rate_hz = scenario.controller_rate_hz if scenario is not None else 250.0
        lo, hi = CTRL_HZ_RANGE
        if not lo <= control_rate_hz <= hi:
            raise ValueError(
                f"control rate {control_rate_hz:g} Hz out of SIM_CTRL_HZ's range {lo:g}-{hi:g}"
            )
        self.params = self._make_params(float(control_rate_hz))
        self.autopilot = Autopilot(
            vehicle,
            self.personality,
            self.params,
            self.plant.dt_s,
            initial=self._estimate(),
            rate_loop_hz=rate_loop_hz,
            position_loop_hz=position_loop_hz,
            firmware=firmware,
        )
        hover = "MPC_THR_HOVER" if self.personality is SimPersonality.PX4 else "MOT_THST_HOVER"
        self.params.force(hover, self.autopilot.true_hover_thrust())
        for name, value in (params or {}).items():
            if not self.params.set(name, value):
                raise ValueError(f"parameter {name} = {value!r}: unknown, read-only or invalid")
        self.unstreamed: frozenset[str] = frozenset()
        if firmware and self.personality is SimPersonality.ARDUPILOT:
            self.unstreamed = ARDUPILOT_UNSTREAMED
        self.streams = StreamScheduler(
            self.plant.dt_s,
            {k: v for k, v in DEFAULT_RATES_HZ.items() if k not in self.unstreamed},
        )
        self._init_estimator(seed)
        self.mav, self._sink = encoder(signing_key)
        self.signing = signing_key is not None
        #: systems obeyed (None: the first that talks to us, once it has)
        self.allow_sysids = None if allow_sysids is None else frozenset(allow_sysids)
        #: whether the last :meth:`receive` held a frame that was obeyed
        self.accepted = False
        self._parsers: dict[object, mavlink.MAVLink] = {}
        self._budgets: dict[object, _Budget] = {}  # sources that sent an obeyed frame
        self._strangers = _Budget()  # one budget for every other address
        self._work = float(MESSAGE_BURST)
        self._recent: dict[tuple[int, int], deque] = {}
        #: the newest message of each state stream (lockstep re-sends it, see _resend_state)
        self._last_state: dict[str, mavlink.MAVLink_message] = {}
        self._stepping = True
        self.rx = self._parser(None)
        self.telemetry = Telemetry(self)
        self.boot_unix_us = int(time.time() * 1e6)
        self._reported: set[str] = set()
        self._handlers = {
            "COMMAND_LONG": self._on_command_long,
            "COMMAND_INT": self._on_command_int,
            "SET_MODE": self._on_set_mode,
            "SET_ATTITUDE_TARGET": self._on_attitude_target,
            "SET_POSITION_TARGET_LOCAL_NED": self._on_position_target,
            "SET_ACTUATOR_CONTROL_TARGET": self._on_actuator_target,
            "PARAM_REQUEST_LIST": self._on_param_list,
            "PARAM_REQUEST_READ": self._on_param_read,
            "PARAM_SET": self._on_param_set,
            "TIMESYNC": self._on_timesync,
            "PING": self._on_ping,
            "HEARTBEAT": self._on_heartbeat,
            "REQUEST_EVENT": self._on_request_event,
        }

    def _init_estimator(self, seed: int) -> None:
        """``--firmware``: the estimator publishes every ``estimator_period_s`` (held
        samples, with its velocity error); the state streams send only what it updated."""
        self.gcs_seen = False
        self._events = EventLog()
        self._est_every = 0
        if not self.firmware:
            return
        self._est_every = max(1, round(estimator_period_s(self.personality) / self.dt_s))
        self._est_error = EstimateError(ESTIMATE_ERRORS[self.personality], seed)
        self._est_seq = 0
        self._stream_seq: dict[str, int] = {}
        self._held: dict[str, Measurement] = {}
        self._publish_estimate()

    def _publish_estimate(self) -> None:
        pos = self._measure("position")
        v_err = self._est_error.at(pos.t_s)
        self._held = {
            "position": dataclasses.replace(pos, v_enu=pos.v_enu + v_err),
            "attitude": self._measure("attitude"),
        }
        self._est_seq += 1
        self._est_t_s = self.plant.t_s

    # -- construction helpers --------------------------------------------------------
    def _init_sensors(self, scenario: ScenarioConfig | None, seed: int) -> None:
        cfg = scenario.sensors if scenario is not None else None
        model = SensorModel(cfg, seed)
        self.sensor_sigmas = {
            "position": model.cfg.position.position_sigma_m,
            "velocity": model.cfg.position.velocity_sigma_m_s,
            "attitude": math.radians(model.cfg.attitude.attitude_sigma_deg),
        }
        self._eager: list[SensorModel] = []
        self._lazy: dict[str, SensorModel] = {}
        for kind in KINDS:
            sub = getattr(model.cfg, kind)
            one = SensorModel(cfg, seed, kinds=(kind,))
            if sub.rate_hz is None and sub.latency_s == 0.0:
                self._lazy[kind] = one
            else:
                self._eager.append(one)
        self._latest: dict[str, Measurement] = {}
        self._latest_k: dict[str, int] = {}
        self._exact_initial()
        self._poll_eager()

    def _exact_initial(self) -> None:
        """Noise-free samples at t = 0, reported until the sensors deliver their first."""
        s, t = self.plant.state, self.plant.t_s
        acc = self.plant.specific_force_flu()
        self._latest = {
            "position": Measurement("position", t, t, p_enu=s.p_enu, v_enu=s.v_enu),
            "attitude": Measurement("attitude", t, t, q_enu_flu=s.q_enu_flu, w_flu=s.w_flu),
            "imu": Measurement("imu", t, t, accel_flu=acc, gyro_flu=s.w_flu),
        }

    def _make_params(self, control_rate_hz: float) -> ParamStore:
        v = self.vehicle
        px4 = self.personality is SimPersonality.PX4
        specs = (px4_specs if px4 else ardupilot_specs)(0.5)
        if self.firmware:
            specs += firmware_specs(px4)
        c = self.counters
        from ..autopilot.allocation import ControlAllocator

        alloc = ControlAllocator.from_vehicle(v)
        tau = alloc.torque_per_unit_nm

        def ro(name: str, value: float, kind: str = "f", doc: str = "") -> ParamSpec:
            return ParamSpec(name, value, kind, doc=doc, readonly=True)

        def live(name: str, getter: Callable[[], float], doc: str) -> ParamSpec:
            return ParamSpec(name, 0, "i", doc=doc, getter=getter)

        sim = [
            ParamSpec(
                "SIM_CTRL_HZ",
                control_rate_hz,
                "f",
                *CTRL_HZ_RANGE,
                "lockstep: each setpoint advances 1/SIM_CTRL_HZ of simulated time",
            ),
            ro("SIM_PHYS_HZ", 1.0 / self.plant.dt_s, doc="physics rate [Hz]"),
            ro("SIM_T_MAX_N", v.max_thrust_n, doc="collective thrust at u = 1 [N]"),
            ro("SIM_TAU_R_NM", float(tau[0]), doc="roll torque of normalised 1 [N m]"),
            ro("SIM_TAU_P_NM", float(tau[1]), doc="pitch torque of normalised 1 [N m]"),
            ro("SIM_TAU_Y_NM", float(tau[2]), doc="yaw torque of normalised 1 [N m]"),
            ro("SIM_OMEGA_MAX", v.omega_max_rad_s, doc="rotor speed of control 1 [rad/s]"),
            ro("SIM_OMEGA_MIN", v.omega_min_rad_s, doc="lowest rotor speed [rad/s]"),
            ro("SIM_N_ROTORS", v.n_rotors, "i", "rotors (config order)"),
            live("SIM_LOCKSTEP", lambda: int(self.lockstep), "1: lockstep mode"),
            live("SIM_ERR_CRC", lambda: c.crc, "frames with a bad CRC"),
            live("SIM_ERR_PREFIX", lambda: c.prefix, "garbage byte runs"),
            live("SIM_ERR_TRUNC", lambda: c.truncated, "truncated frames"),
            live("SIM_ERR_MALFORM", lambda: c.malformed, "other malformed frames"),
            live("SIM_ERR_UNKNOWN", lambda: c.unknown, "unknown message ids"),
            live("SIM_ERR_TARGET", lambda: c.wrong_target, "wrong target ids"),
            live("SIM_ERR_NONFIN", lambda: c.nonfinite, "NaN/Inf setpoints"),
            live("SIM_ERR_RANGE", lambda: c.range, "out-of-range values"),
            live("SIM_ERR_IGNORED", lambda: c.ignored, "setpoints ignored"),
            live("SIM_ERR_REJECT", lambda: c.rejected, "commands not accepted"),
            live("SIM_ERR_INTERNAL", lambda: c.internal, "internal errors"),
            live("SIM_ERR_SOURCE", lambda: c.source, "frames of systems not obeyed"),
            live("SIM_ERR_SIGN", lambda: c.signature, "unsigned / badly signed frames"),
            live("SIM_ERR_RATE", lambda: c.rate, "datagrams over a source's rate"),
            live("SIM_ERR_FLOOD", lambda: c.flood, "messages over the per-step bound"),
            live("SIM_ERR_DUP", lambda: c.duplicate, "duplicate / re-sent setpoints"),
        ]
        return ParamStore(specs + sim)

    # -- time and state --------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """Simulated time since boot [s]."""
        return self.plant.t_s

    @property
    def estimate_time_s(self) -> float:
        """When the state the streams carry was formed [s]: ``--firmware`` the estimator's
        last publication, else now (the newest delivered samples are read when sent)."""
        return self._est_t_s if self._est_every else self.plant.t_s

    @property
    def dt_s(self) -> float:
        """Physics step [s]."""
        return self.plant.dt_s

    @property
    def control_period_s(self) -> float:
        """Lockstep: simulated time one setpoint advances (1 / SIM_CTRL_HZ)."""
        return 1.0 / self.params.get("SIM_CTRL_HZ")

    def _estimate(self) -> Estimate:
        return Estimate.exact(self.plant.state)

    def measurement(self, kind: str) -> Measurement:
        """The newest ``kind`` sample the vehicle reports (``--firmware``: position and
        attitude as the estimator last published them)."""
        if self._est_every and kind in ESTIMATED:
            return self._held[kind]
        return self._measure(kind)

    def _measure(self, kind: str) -> Measurement:
        """The newest ``kind`` sample of the sensors (lazy exact kinds sampled now)."""
        lazy = self._lazy.get(kind)
        k = self.plant.step_index
        if lazy is not None and self._latest_k.get(kind) != k:
            got = lazy.poll(self.plant.t_s, self.plant)
            if got:
                self._latest[kind] = got[-1]
            self._latest_k[kind] = k
        return self._latest[kind]

    def _poll_eager(self) -> None:
        for model in self._eager:
            for m in model.poll(self.plant.t_s, self.plant):
                self._latest[m.kind] = m

    def step(self) -> None:
        """One physics step (see the module docstring for the order)."""
        ap, plant = self.autopilot, self.plant
        omega = ap.step(plant.t_s, self._estimate(), plant.landed, plant.crashed)
        plant.step(omega)
        self._work = min(self._work + MESSAGES_PER_STEP, float(MESSAGE_BURST))
        if self._eager:
            self._poll_eager()
        t = plant.t_s
        if self._est_every and plant.step_index % self._est_every == 0:
            self._publish_estimate()
        for name in self.streams.due(t):
            if name in STATE_STREAMS and not self._estimate_updated(name):
                continue
            msg = self.telemetry.build(name)
            if msg is not None:
                self.send(msg)
                if name in STATE_STREAMS:
                    self._last_state[name] = msg
        if ap.events:
            for event in ap.events:
                self._announce(event)
            ap.events.clear()
        if self._px4_events():
            current = self._events.current_sequence(t)
            if current is not None:
                self.send(current)

    def _px4_events(self) -> bool:
        """Whether this vehicle speaks PX4's events protocol (PX4 with ``--firmware``)."""
        return self.firmware and self.personality is SimPersonality.PX4

    def _on_request_event(self, msg: RequestEventMessage) -> None:
        """REQUEST_EVENT addressed to us: the events still held, errors for the others."""
        if not self._px4_events() or msg.target_system not in (0, SYSTEM_ID):
            return
        for reply in self._events.answer(msg, msg.get_srcSystem(), msg.get_srcComponent()):
            self.send(reply)

    def _estimate_updated(self, name: str) -> bool:
        """``--firmware``: whether the estimator published since stream ``name`` last sent
        (PX4's streams send a uORB topic only when it updated: ODOMETRY.hpp)."""
        if not self._est_every:
            return True
        if self._stream_seq.get(name) == self._est_seq:
            return False
        self._stream_seq[name] = self._est_seq
        return True

    def _announce(self, event: Announcement) -> None:
        """An autopilot announcement: PX4 ``--firmware`` sends its EVENT (id 410) and a
        STATUSTEXT only once a GCS heartbeat was heard (STATUSTEXT.hpp); otherwise the
        STATUSTEXT."""
        if self._px4_events():
            if event.px4_event:
                self.send(self._events.record(event.px4_event, event.args, round(self.t_s * 1e3)))
            if not self.gcs_seen:
                return
        self.say(event.severity, event.text)

    def advance(self, duration_s: float) -> None:
        """Whole physics steps covering ``duration_s`` (rounded to the step)."""
        for _ in range(round(duration_s / self.plant.dt_s)):
            self.step()

    # -- output ----------------------------------------------------------------------
    def send(self, msg: mavlink.MAVLink_message) -> None:
        self.mav.send(msg)
        self.counters.sent += 1

    def say(self, severity: int, text: str) -> None:
        """STATUSTEXT (at most 50 characters)."""
        self.send(self.mav.statustext_encode(severity, text[:50].encode("ascii", "replace")))

    def take_output(self) -> list[bytes]:
        """Frames produced since the last call, oldest first."""
        frames, self._sink.frames = self._sink.frames, []
        return frames

    def send_requested(self, msg_id: int) -> bool:
        """REQUEST_MESSAGE: send one instance of ``msg_id`` now; False if unavailable."""
        if msg_id == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            self.send(self._autopilot_version())
            return True
        name = NAME_OF.get(msg_id)
        if name is None or name in self.unstreamed:
            return False
        msg = self.telemetry.build(name)
        if msg is None:
            return False
        self.send(msg)
        return True

    def _autopilot_version(self) -> mavlink.MAVLink_autopilot_version_message:
        caps = (
            M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | M.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
            | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
            | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        )
        px4 = self.personality is SimPersonality.PX4
        if px4:
            caps |= M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
            version = (1 << 24) | (14 << 16) | (0 << 8) | M.FIRMWARE_VERSION_TYPE_OFFICIAL
        else:
            caps |= M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
            version = (4 << 24) | (5 << 16) | (0 << 8) | M.FIRMWARE_VERSION_TYPE_OFFICIAL
        custom = b"mcopter\x00"
        if self.firmware:  # the builds in ../shared/firmware: version and git hash
            version, custom = FIRMWARE_VERSIONS[px4]
        return self.mav.autopilot_version_encode(
            caps,
            version,
            0,
            0,
            0,
            list(custom),
            [0] * 8,
            [0] * 8,
            0,
            0,
            0x4D43_4F50_5445_5231,
            [0] * 18,
        )

    # -- input -----------------------------------------------------------------------
    def receive(self, data: bytes, *, datagram: bool = True, source: object = None) -> int:
        """Parse and handle received bytes; returns how many fresh setpoints they held.

        ``datagram``: the bytes are one whole UDP datagram, so a partial frame at its end
        is a truncated frame (dropped, counted) rather than the start of the next read.
        ``source``: where they came from (a UDP address; None: the one stream), which
        selects the parser and the byte budget. :attr:`accepted` tells afterwards whether
        they held a frame that was obeyed.
        """
        self.accepted = False
        budget = self._budgets.get(source, self._strangers)
        if not budget.take(len(data), self.t_s, self._source_rate()):
            self._count("rate", "datagrams beyond a source's rate")
            return 0
        rx = self._parser(source)
        msgs = rx.parse_buffer(data) or []
        if datagram and reset_parser(rx):
            self._count("truncated", "a truncated frame")
        n = 0
        for msg in msgs:
            try:
                n += self.handle(msg)
            except Exception as exc:  # never let one message stop the vehicle
                self.counters.internal += 1
                self.say(M.MAV_SEVERITY_ERROR, f"sim: {type(exc).__name__} on {msg.get_type()}")
        if self.accepted and source not in self._budgets:
            _bounded(self._budgets, source, _Budget(SOURCE_BURST_BYTES, self.t_s))
        return n

    def _parser(self, source: object) -> mavlink.MAVLink:
        rx = self._parsers.get(source)
        if rx is None:
            rx = decoder(self.mav.signing if self.signing else None)
            _bounded(self._parsers, source, rx)
        return rx

    def _source_rate(self) -> float:
        return max(SOURCE_BYTES_PER_S, SOURCE_BYTES_PER_PERIOD * self.params.get("SIM_CTRL_HZ"))

    def _count(self, what: str, text: str) -> None:
        setattr(self.counters, what, getattr(self.counters, what) + 1)
        if what not in self._reported:
            self._reported.add(what)
            self.say(M.MAV_SEVERITY_NOTICE, f"sim: ignored {text} (SIM_ERR_*)")

    def handle(self, msg: mavlink.MAVLink_message) -> int:
        """Handle one decoded message; 1 if it was a setpoint that advances lockstep time."""
        kind = msg.get_type()
        if kind == "BAD_DATA":
            reason = str(msg.reason)
            if "signature" in reason.lower():
                self._count("signature", "an unsigned or badly signed frame")
            elif "CRC" in reason:
                self._count("crc", "a frame with a bad CRC")
            elif "prefix" in reason.lower():
                self._count("prefix", "bytes that are not MAVLink")
            else:
                self._count("malformed", "a malformed frame")
            return 0
        if kind.startswith("UNKNOWN_"):
            if self.signing:  # pymavlink returns these before it checks the signature
                self._count("signature", "an unsigned or badly signed frame")
            else:
                self._count("unknown", "an unknown message id")
            return 0
        c = self.counters
        c.frames += 1
        c.by_type[kind] = c.by_type.get(kind, 0) + 1
        if (msg.get_srcSystem(), msg.get_srcComponent()) == (SYSTEM_ID, COMPONENT_ID):
            c.own += 1
            return 0
        if kind == "HEARTBEAT" and msg.type == M.MAV_TYPE_GCS:
            self.gcs_seen = True  # where STATUSTEXT goes, whoever is obeyed
        if not self._obeyed(msg.get_srcSystem()):
            return 0
        self.accepted = True
        handler = self._handlers.get(kind)
        if handler is None:
            return 0
        if self._work < 1.0:
            self._count("flood", "messages beyond the per-step work bound")
            return 0
        self._work -= 1.0
        if kind in SETPOINT_TYPES:
            fresh, latest = self._fresh(msg)
            if not fresh:
                c.duplicate += 1
                if latest:  # a copy of the newest: refreshes it, does not step
                    self._stepping = False
                    try:
                        handler(msg)
                    finally:
                        self._stepping = True
                    if self.lockstep:  # the client re-sends: it lacks the state it awaits
                        self._resend_state()
                return 0
        return handler(msg)

    def _resend_state(self) -> None:
        """In lockstep, a re-send of the newest setpoint means the client's watchdog fired:
        the state it waits for was lost, so the newest state messages go out again (time
        does not move; the client takes a sample it has not seen, a repeat it skips)."""
        for msg in self._last_state.values():
            self.send(msg)
        self.counters.state_resends += 1

    def _obeyed(self, sysid: int) -> bool:
        """Whether frames of system ``sysid`` are obeyed (the first talker, if none is set)."""
        if self.allow_sysids is None and sysid not in (0, SYSTEM_ID):
            self.allow_sysids = frozenset((sysid,))  # silently: no STATUSTEXT to a client
        if self.allow_sysids is not None and sysid in self.allow_sysids:
            return True
        self._count("source", f"system {sysid}: not obeyed")
        return False

    def _fresh(self, msg: mavlink.MAVLink_message) -> tuple[bool, bool]:
        """(whether a setpoint is fresh, whether it repeats the newest one of its source)."""
        key = (msg.get_srcSystem(), msg.get_srcComponent())
        recent = self._recent.get(key)
        if recent is None:
            recent = self._recent[key] = deque(maxlen=DUPLICATE_WINDOW)
        mid, seq, payload = msg.get_msgId(), msg.get_seq(), bytes(msg.get_payload() or b"")
        stamp = getattr(msg, "time_boot_ms", None)
        stamped = (getattr(msg, "time_usec", 0) if stamp is None else stamp) != 0
        for age, entry in enumerate(reversed(recent)):
            if entry.mid != mid or entry.payload != payload:
                continue
            if seq in entry.seqs or stamped:
                entry.seqs.add(seq)
                return False, age == 0  # a duplicated datagram or a re-send
        recent.append(_Recent(mid, payload, {seq}))
        return True, True

    # -- commands --------------------------------------------------------------------
    def _ack(self, msg: mavlink.MAVLink_message, command: int, result: int) -> None:
        self.send(
            self.mav.command_ack_encode(
                command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
            )
        )
        if result != ACCEPTED:
            self.counters.rejected += 1

    def _on_command(self, msg: mavlink.MAVLink_message, cmd: commands.Command) -> int:
        self.counters.commands += 1
        if not commands.target_ok(
            self.personality, cmd.command, msg.target_system, msg.target_component
        ):
            self.counters.wrong_target += 1
            if self.personality is SimPersonality.PX4:
                self._ack(msg, cmd.command, FAILED)
            return 0
        self._ack(msg, cmd.command, commands.execute(self, cmd))
        return 0

    def _on_command_long(self, msg: mavlink.MAVLink_message) -> int:
        return self._on_command(msg, commands.Command.from_long(msg))

    def _on_command_int(self, msg: mavlink.MAVLink_message) -> int:
        return self._on_command(msg, commands.Command.from_int(msg))

    def _on_set_mode(self, msg: mavlink.MAVLink_message) -> int:
        if msg.target_system != SYSTEM_ID:
            self.counters.wrong_target += 1
            return 0
        custom = int(msg.custom_mode)
        if self.personality is SimPersonality.PX4:
            result = commands.set_custom_mode(self, (custom >> 16) & 0xFF, (custom >> 24) & 0xFF)
            self._ack(msg, M.MAV_CMD_DO_SET_MODE, result)
        else:
            result = commands.set_custom_mode(self, custom, 0)
            self._ack(msg, M.MAVLINK_MSG_ID_SET_MODE, result)
        return 0

    # -- setpoints -------------------------------------------------------------------
    def _setpoint_target_ok(self, msg: mavlink.MAVLink_message) -> bool:
        ok = msg.target_system in (0, SYSTEM_ID) and msg.target_component in (0, COMPONENT_ID)
        if not ok:
            self.counters.wrong_target += 1
        return ok

    def _submit(self, decoded: decode.Decoded) -> int:
        c = self.counters
        if decoded.clipped:
            c.range += 1
        if decoded.status == "nonfinite":
            self._count("nonfinite", "a setpoint with NaN/Inf")
            return 0
        if decoded.status == "range":
            self._count("range", "an unsupported setpoint")
            return 0
        if decoded.status == "ignored":
            c.ignored += 1
            return 1
        c.setpoints += self._stepping
        if decoded.status == "reinit":
            self.autopilot.guided_reinit(self.t_s)
            return 1
        if not self.autopilot.submit(decoded.setpoint, self.t_s):
            c.ignored += 1
        return 1

    def _on_attitude_target(self, msg: mavlink.MAVLink_message) -> int:
        if not self._setpoint_target_ok(msg):
            return 0
        return self._submit(decode.attitude_target(msg, self.personality, self.params))

    def _on_position_target(self, msg: mavlink.MAVLink_message) -> int:
        if not self._setpoint_target_ok(msg):
            return 0
        s = self.plant.state
        return self._submit(
            decode.position_target(
                msg, self.personality, tuple(s.q_enu_flu.tolist()), tuple(s.p_enu.tolist())
            )
        )

    def _on_actuator_target(self, msg: mavlink.MAVLink_message) -> int:
        if not self._setpoint_target_ok(msg):
            return 0
        return self._submit(decode.actuator_control_target(msg, self.vehicle))

    # -- parameters ------------------------------------------------------------------
    def _param_target_ok(self, msg: mavlink.MAVLink_message) -> bool:
        systems = (SYSTEM_ID,) if self.personality is SimPersonality.PX4 else (0, SYSTEM_ID)
        ok = msg.target_system in systems and msg.target_component in (0, COMPONENT_ID)
        if not ok:
            self.counters.wrong_target += 1
        return ok

    def _send_param(self, name: str) -> None:
        self.send(param_value(self.mav, self.params, name, self.personality))

    def _on_param_list(self, msg: mavlink.MAVLink_message) -> int:
        if self._param_target_ok(msg):
            for name in self.params.names:
                self._send_param(name)
        return 0

    def _on_param_read(self, msg: mavlink.MAVLink_message) -> int:
        if not self._param_target_ok(msg):
            return 0
        if msg.param_index >= 0:
            name = self.params.name_at(msg.param_index)
        else:
            name = _param_name(msg.param_id)
            name = name if name in self.params else None
        if name is None:
            self._count("range", "a request for an unknown parameter")
            return 0
        self._send_param(name)
        return 0

    def _on_param_set(self, msg: mavlink.MAVLink_message) -> int:
        if not self._param_target_ok(msg):
            return 0
        name = _param_name(msg.param_id)
        if name not in self.params:
            self._count("range", "a PARAM_SET of an unknown parameter")
            return 0
        spec = self.params.spec(name)
        value = decode_value(msg.param_value, spec.kind, self.personality)
        if name == "SIM_CTRL_HZ" and value and not whole_multiple(1.0 / self.dt_s, value):
            value = None  # lockstep would round its period to whole physics steps
        if value is None or not self.params.set(name, value):
            self._count("range", "a refused PARAM_SET")
        self._send_param(name)
        return 0

    def _on_heartbeat(self, msg: mavlink.MAVLink_message) -> int:
        """ArduPilot ``--firmware``: the GCS failsafe's heartbeat (MAV_GCS_SYSID)."""
        gcs = self.firmware and "MAV_GCS_SYSID" in self.params
        if gcs and msg.get_srcSystem() == self.params.get("MAV_GCS_SYSID"):
            self.autopilot.gcs_heartbeat(self.t_s)
        return 0

    # -- time ------------------------------------------------------------------------
    def _on_timesync(self, msg: mavlink.MAVLink_message) -> int:
        if msg.tc1 == 0:
            self.send(self.mav.timesync_encode(round(self.t_s * 1e9), msg.ts1))
        return 0

    def _on_ping(self, msg: mavlink.MAVLink_message) -> int:
        if msg.target_system == 0 and msg.target_component == 0:
            self.send(
                self.mav.ping_encode(
                    msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent()
                )
            )
        return 0


def _bounded(table: dict, key: object, value: object) -> None:
    """``table[key] = value``, forgetting the oldest entry beyond :data:`MAX_SOURCES`."""
    if key not in table and len(table) >= MAX_SOURCES:
        del table[next(iter(table))]
    table[key] = value


def _param_name(raw: str | bytes) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).rstrip("\x00")


__all__ = [
    "CTRL_HZ_RANGE",
    "ID_OF",
    "MESSAGES_PER_STEP",
    "SETPOINT_TYPES",
    "Counters",
    "VehicleCore",
]
