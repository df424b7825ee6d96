"""PX4 EVENT (id 410) decoding: metadata loading, argument unpacking and formatting, the
fallback for unknown ids, EVENT frames as pymavlink hands them over, and the events protocol
(REQUEST_EVENT, CURRENT_EVENT_SEQUENCE) that catches up on events sent before fly listened."""

from __future__ import annotations

import json
import struct
import time
import types
from pathlib import Path

import pytest
from pymavlink.generator.mavcrc import x25crc

from mcopter_offboard.offboard.link.mav import mavlink
from mcopter_offboard.offboard.link.timesync import Timesync
from mcopter_offboard.offboard.mission.ground import GroundSequence
from mcopter_offboard.offboard.phase import Kind, Phase
from mcopter_offboard.offboard.vehicle.autopilot import PX4, PX4_OFFBOARD
from mcopter_offboard.offboard.vehicle.event_replay import (
    REPLY_WAIT_S,
    EventReplay,
    RequestEvent,
    current_sequence,
)
from mcopter_offboard.offboard.vehicle.events import (
    ENV_VAR,
    EVENT_MESSAGE_TYPES,
    EventCatalog,
    default_catalog_path,
    describe_event_message,
)
from mcopter_offboard.offboard.vehicle.exchange import Exchange
from mcopter_offboard.offboard.vehicle.state import StateAssembler
from mcopter_offboard.offboard.vehicle.view import Commander, VehicleView

ROOT = Path(__file__).resolve().parents[1]
EMPTY = EventCatalog.empty()
PX4_EVENTS = ROOT.parent / "shared/firmware/px4-sih/events/all_events.json"
needs_px4_json = pytest.mark.skipif(
    not PX4_EVENTS.is_file(), reason=f"PX4 event metadata not present at {PX4_EVENTS}"
)


@pytest.fixture(scope="module")
def px4() -> EventCatalog:
    return EventCatalog.load(PX4_EVENTS)


def px4_event_id(message: str) -> int:
    """Id of the one event of the PX4 json with this message, searched in the raw json."""
    data = json.loads(PX4_EVENTS.read_text(encoding="utf-8"))
    found = [
        (int(comp_id) << 24) | int(sub_id)
        for comp_id, comp in data["components"].items()
        for group in comp["event_groups"].values()
        for sub_id, event in group["events"].items()
        if event["message"] == message
    ]
    assert len(found) == 1, found
    return found[0]


# -- the real PX4 metadata -------------------------------------------------------------------


@needs_px4_json
def test_gcs_connection_arming_check(px4):
    event_id = px4_event_id("No connection to the ground control station")
    assert event_id >> 24 == 1  # component 1: PX4's autopilot
    modes_and_index = struct.pack("<IB", 0xFFFFFFFF, 9)  # arguments it carries, not printed
    assert px4.describe(event_id, modes_and_index) == (
        "[px4/check_rc_dl_no_dllink] No connection to the ground control station"
    )
    # the description: the <profile name="dev"> part kept, <param> tags stripped, one line
    assert px4.describe(event_id, modes_and_index, details=True) == (
        "[px4/check_rc_dl_no_dllink] No connection to the ground control station -- To arm, "
        "at least a data link or manual control (RC) must be present. This check can be "
        "configured via NAV_DLL_ACT parameter."
    )


@needs_px4_json
def test_float_argument_with_decimals_and_unit(px4):
    # "Wind speed is above limit ({3:.1m/s})": modes uint32, component index uint8, float
    event_id = px4_event_id("Wind speed is above limit ({3:.1m/s})")
    args = struct.pack("<IBf", 0x4000, 3, 12.345)
    assert px4.describe(event_id, args) == (
        "[px4/check_wind_too_high] Wind speed is above limit (12.3 m/s)"
    )
    # m_v (vertical distance) prints as m, 0 decimals rounds
    event_id = px4_event_id("Holding at {1:.0m_v} above landing waypoint")
    assert px4.describe(event_id, struct.pack("<f", 12.6)).endswith(
        "Holding at 13 m above landing waypoint"
    )


@needs_px4_json
def test_integer_arguments(px4):
    event_id = px4_event_id("Compass inconsistent by {3} degrees")  # int16 argument
    assert px4.describe(event_id, struct.pack("<IBh", 1, 2, -45)).endswith(
        "Compass inconsistent by -45 degrees"
    )
    event_id = px4_event_id("First waypoint far away from Home: {1m} Correct mission loaded?")
    assert px4.describe(event_id, struct.pack("<I", 950)).endswith(
        "First waypoint far away from Home: 950 m Correct mission loaded?"
    )


@needs_px4_json
def test_enum_arguments(px4):
    # px4::navigation_mode_t (uint8): 7 is "Offboard"
    event_id = px4_event_id("Switching to mode '{2}' is currently not possible")
    assert px4.describe(event_id, struct.pack("<IB", 0, 7)) == (
        "[px4/commander_modeswitch_not_avail] Switching to mode 'Offboard' is currently not "
        "possible"
    )
    # uint32, px4::failsafe_action_t, uint16, px4::failsafe_cause_t, printed out of order
    event_id = px4_event_id("{4}: switching to {2} in {3} seconds")
    assert px4.describe(event_id, struct.pack("<IBHB", 0, 7, 5, 2)) == (
        "[px4/commander_failsafe_enter_hold] GCS connection loss: switching to Land in 5 seconds"
    )
    assert px4.describe(event_id, struct.pack("<IBHB", 0, 200, 5, 2)).endswith(
        "GCS connection loss: switching to (unknown: 200) in 5 seconds"
    )


@needs_px4_json
def test_bitfield_enum_arguments(px4):
    # px4::sensor_failover_reason_t is a uint16 bitfield: 1 "No data", 4 "Timeout"
    event_id = px4_event_id("Magnetometer sensor #{1} failure: {2}")
    assert px4.describe(event_id, struct.pack("<BH", 1, 1 | 4)) == (
        "[px4/sensor_failover_mag] Magnetometer sensor #1 failure: No data|Timeout"
    )
    # an undefined bit prints the whole value, as libevents does
    assert px4.describe(event_id, struct.pack("<BH", 0, 4 | 64)).endswith(
        "failure: Timeout|(unknown: 68)"
    )
    # an unqualified enum of component 0 ("common"): calibration_sides_t, 2 is "Nose Down"
    event_id = px4_event_id("Orientation detected: {1}")
    assert event_id >> 24 == 0
    assert px4.describe(event_id, bytes([2, 0])) == (
        "[common/cal_orientation_detected] Orientation detected: Nose Down"
    )


@needs_px4_json
def test_unknown_id_gives_id_and_raw_arguments(px4):
    assert px4.describe(0x01ABCDEF, bytes([1, 2, 0, 0]) + bytes(36)) == (
        "PX4 event 0x01abcdef (component 1, sub-id 11259375), arguments 0102"
    )
    assert len(px4) == 330


def test_empty_catalog_gives_the_fallback():
    catalog = EventCatalog.empty()
    assert len(catalog) == 0
    assert catalog.describe(0x0167C97B, b"") == (
        "PX4 event 0x0167c97b (component 1, sub-id 6801787), arguments (all zero)"
    )
    assert catalog.describe(0x0000044D, bytes([0xFF, 0x10])) == (
        "PX4 event 0x0000044d (component 0, sub-id 1101), arguments ff10"
    )


# -- invalid files ---------------------------------------------------------------------------


def test_missing_file_is_a_value_error_naming_it(tmp_path):
    path = tmp_path / "nope.json"
    with pytest.raises(ValueError, match=r"nope\.json: cannot read") as info:
        EventCatalog.load(path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("{not json", "invalid JSON at line 1"),
        ("[]", "no 'components' object"),
        ('{"version": 2, "components": []}', "no 'components' object"),
        ('{"version": 1, "components": {}}', "format version 1, need 2"),
        (
            '{"version": 2, "components": {"1": {"namespace": "px4", "event_groups": '
            '{"g": {"events": {"5": {"name": "x"}}}}}}}',
            "missing key 'message'",
        ),
        ('{"version": 2, "components": {"one": {"namespace": "px4"}}}', "invalid literal"),
    ],
)
def test_invalid_file_is_a_value_error_naming_it(tmp_path, text, why):
    path = tmp_path / "bad_events.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError, match=r"PX4 event metadata .*bad_events\.json: ") as info:
        EventCatalog.load(path)
    assert why in str(info.value)
    assert "\n" not in str(info.value)


def test_default_catalog_path_is_the_environment_variable(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    assert default_catalog_path() is None
    monkeypatch.setenv(ENV_VAR, "")
    assert default_catalog_path() is None
    monkeypatch.setenv(ENV_VAR, "/opt/px4/all_events.json")
    assert default_catalog_path() == Path("/opt/px4/all_events.json")


# -- a synthetic catalog: exact formatting -----------------------------------------------------

SYNTHETIC = {
    "version": 2,
    "components": {
        "0": {
            "namespace": "common",
            "enums": {
                "side_t": {
                    "type": "uint8_t",
                    "is_bitfield": True,
                    "entries": {"1": {"name": "a", "description": "Up"}},
                },
                "ratio_t": {"type": "float", "entries": {}},  # not an integer: skipped
            },
            "event_groups": {},
        },
        "7": {
            "namespace": "demo",
            "enums": {
                "mode_t": {
                    "type": "uint8_t",
                    "entries": {
                        "0": {"name": "manual", "description": "Manual"},
                        "7": {"name": "offboard", "description": "Offboard"},
                    },
                },
                "bits_t": {
                    "type": "uint16_t",
                    "is_bitfield": True,
                    "separator": ", ",
                    "entries": {
                        "1": {"name": "a", "description": "A"},
                        "4": {"name": "c", "description": "C"},
                    },
                },
            },
            "event_groups": {
                "g": {
                    "events": {
                        "1": {
                            "name": "numbers",
                            "message": "v {1:.2m/s}, h {2:.0m_v}, n {3}, raw {1}, d {4} and {5:m}",
                            "arguments": [
                                {"name": "v", "type": "float"},
                                {"name": "h", "type": "float"},
                                {"name": "n", "type": "int16_t"},
                                {"name": "d", "type": "float"},
                                {"name": "u", "type": "uint16_t"},
                            ],
                        },
                        "2": {
                            "name": "enums",
                            "message": "mode {1}, bits {2}, side {3}, other {4}, none {5}",
                            "arguments": [
                                {"name": "m", "type": "mode_t"},
                                {"name": "b", "type": "demo::bits_t"},
                                {"name": "s", "type": "common::side_t"},
                                {"name": "o", "type": "mode_t"},
                                {"name": "z", "type": "bits_t"},
                            ],
                        },
                        "3": {
                            "name": "markup",
                            "message": (
                                "Lit \\<b\\> \\{1\\} <param>P_{1}</param> "
                                '<a href="https://x">see {1}</a> '
                                '<profile name="dev">dev {1}</profile>'
                                '<profile name="!dev">normal</profile>'
                                '<profile name="normal">N</profile>'
                                "<x>gone</x> end {2} {0} {9} {x <open"
                            ),
                            "description": "Line one.\n\n  Line {2}.\n",
                            "arguments": [
                                {"name": "big", "type": "uint64_t"},
                                {"name": "neg", "type": "int64_t"},
                            ],
                        },
                        "4": {
                            "name": "skipped",
                            "message": "never {1}",
                            "arguments": [{"name": "r", "type": "ratio_t"}],
                        },
                        "5": {
                            "name": "widths",
                            "message": "{1} {2} {3} {4}",
                            "arguments": [
                                {"name": "a", "type": "int8_t"},
                                {"name": "b", "type": "uint32_t"},
                                {"name": "c", "type": "int32_t"},
                                {"name": "d", "type": "uint8_t"},
                            ],
                        },
                        "6": {
                            "name": "overflow",
                            "message": "{5} {6}",
                            "arguments": [{"name": f"q{i}", "type": "uint64_t"} for i in range(6)],
                        },
                    }
                }
            },
        },
    },
}


@pytest.fixture
def synthetic(tmp_path) -> EventCatalog:
    path = tmp_path / "events.json"
    path.write_text(json.dumps(SYNTHETIC), encoding="utf-8")
    return EventCatalog.load(path)


def demo(sub_id: int) -> int:
    return (7 << 24) | sub_id


def test_synthetic_numbers(synthetic):
    args = struct.pack("<ffhfH", 1.23456, 9.6, -7, 0.1, 120)
    assert synthetic.describe(demo(1), args) == (
        "[demo/numbers] v 1.23 m/s, h 10 m, n -7, raw 1.23456, d 0.1 and 120 m"
    )


def test_synthetic_enums(synthetic):
    args = struct.pack("<BHBBH", 7, 1 | 4 | 8, 1, 9, 0)
    assert synthetic.describe(demo(2), args) == (
        "[demo/enums] mode Offboard, bits A, C, (unknown: 13), side Up, other (unknown: 9), none"
    )


def test_synthetic_markup_and_escapes(synthetic):
    args = struct.pack("<Qq", 2**40, -5)
    assert synthetic.describe(demo(3), args) == (
        "[demo/markup] Lit <b> {1} P_{1} see {1} dev 1099511627776 end -5 {0} {9} {x <open"
    )
    assert synthetic.describe(demo(3), args, details=True).endswith(" -- Line one. Line -5.")


def test_synthetic_widths_and_short_arguments(synthetic):
    # int8 -1, uint32 4e9, then the argument bytes end: the rest reads as 0
    assert synthetic.describe(demo(5), struct.pack("<bI", -1, 4_000_000_000)) == (
        "[demo/widths] -1 4000000000 0 0"
    )
    # six uint64 need 48 bytes: the sixth lies past the message's 40 and reads as 0
    args = struct.pack("<5Q", 1, 2, 3, 4, 5) + struct.pack("<Q", 6)
    assert synthetic.describe(demo(6), args) == "[demo/overflow] 5 0"


def test_synthetic_unresolvable_argument_type_skips_the_event(synthetic):
    assert len(synthetic) == 5
    assert synthetic.describe(demo(4), b"").startswith("PX4 event 0x07000004 (component 7")


# -- EVENT messages as pymavlink delivers them -------------------------------------------------


def event_frame(
    event_id: int, log_levels: int, arguments: bytes, seq: int = 0, sequence: int = 42
) -> bytes:
    """A MAVLink 2 EVENT frame as PX4 sends it (mavlink common.xml: payload <IIHBBB40s,
    CRC extra 160), with the trailing zero bytes of the payload truncated."""
    payload = struct.pack(
        "<IIHBBB40s",
        event_id,
        123_456,
        sequence,
        191,
        255,
        log_levels,
        arguments.ljust(40, b"\0"),
    )
    return px4_frame(410, payload, 160, seq)


def parse(frame: bytes) -> object:
    msgs = mavlink.MAVLink(None).parse_buffer(frame)
    assert msgs is not None and len(msgs) == 1
    return msgs[0]


@needs_px4_json
def test_received_event_frame(px4):
    event_id = px4_event_id("No connection to the ground control station")
    frame = event_frame(event_id, 0x63, struct.pack("<IB", 0x4000, 9))
    msg = parse(frame)
    # ArduPilot's pymavlink dialects have no EVENT: it arrives as UNKNOWN_410
    assert msg.get_type() in EVENT_MESSAGE_TYPES
    assert describe_event_message(msg, px4) == (
        "error: [px4/check_rc_dl_no_dllink] No connection to the ground control station"
    )
    # with no metadata: the raw id and arguments
    assert describe_event_message(msg, EventCatalog.empty()) == (
        "error: PX4 event 0x0167c97b (component 1, sub-id 6801787), arguments 0040000009"
    )


def test_received_event_frame_with_float_argument(synthetic):
    msg = parse(event_frame(demo(1), 0x44, struct.pack("<ffhfH", 2.5, 3.0, 4, 0.25, 0)))
    assert describe_event_message(msg, synthetic) == (
        "warning: [demo/numbers] v 2.50 m/s, h 3 m, n 4, raw 2.5, d 0.25 and 0 m"
    )


def test_corrupt_event_frame_is_a_value_error(synthetic):
    # pymavlink checks no CRC of a message it does not know: it hands over UNKNOWN_410 as is
    frame = bytearray(event_frame(demo(1), 0x44, struct.pack("<f", 2.5)))
    frame[12] ^= 0x01
    with pytest.raises(ValueError, match="bad CRC"):
        describe_event_message(mavlink.MAVLink_unknown(410, frame), synthetic)
    with pytest.raises(ValueError, match="bad length"):
        describe_event_message(mavlink.MAVLink_unknown(410, frame[:-3]), synthetic)


class FakeEvent:
    """An EVENT message of a dialect that has it: the generated class's fields."""

    def __init__(self, event_id: int, log_levels: int, arguments: bytes) -> None:
        self.id = event_id
        self.log_levels = log_levels
        self.arguments = list(arguments.ljust(40, b"\0"))
        self.event_time_boot_ms = 1000
        self.sequence = 9

    def get_type(self) -> str:
        return "EVENT"


@pytest.mark.parametrize(
    ("log_levels", "prefix"),
    [(0x00, "emergency"), (0x63, "error"), (0x76, "info"), (0x07, "debug"), (0x0A, "level 10")],
)
def test_event_message_fields_and_log_levels(synthetic, log_levels, prefix):
    msg = FakeEvent(demo(2), log_levels, struct.pack("<BHBBH", 0, 4, 0, 7, 1))
    assert describe_event_message(msg, synthetic) == (
        f"{prefix}: [demo/enums] mode Manual, bits C, side , other Offboard, none A"
    )


def test_other_messages_are_refused(synthetic):
    heartbeat = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
    with pytest.raises(ValueError, match="not an EVENT message: HEARTBEAT"):
        describe_event_message(heartbeat, synthetic)


# -- the events protocol: catching up on events sent before we listened ------------------------


def px4_frame(msg_id: int, payload: bytes, crc_extra: int, seq: int = 0) -> bytes:
    """A MAVLink 2 frame from PX4 (system 1, component 1), trailing payload zeros truncated."""
    payload = payload.rstrip(b"\0") or b"\0"
    header = struct.pack("<BBBBBBBHB", 0xFD, len(payload), 0, 0, seq, 1, 1, msg_id, 0)
    crc = x25crc(header[1:] + payload)
    crc.accumulate([crc_extra])
    return header + payload + struct.pack("<H", crc.crc)


def current_sequence_frame(sequence: int, flags: int = 0) -> bytes:
    """CURRENT_EVENT_SEQUENCE (411, common.xml: <HB sequence, flags, CRC extra 106)."""
    return px4_frame(411, struct.pack("<HB", sequence, flags), 106)


class _Wire:
    def __init__(self) -> None:
        self.data = bytearray()

    def write(self, buf: bytes) -> None:
        self.data += buf


def test_request_event_frame_bytes():
    """REQUEST_EVENT 65524..7 to 1/1 from 255/191, packet 0: common.xml's <HHBB payload
    (first, last, target system, target component), CRC extra 33, unsigned MAVLink 2."""
    wire = _Wire()
    mav = mavlink.MAVLink(wire, srcSystem=255, srcComponent=191)
    mav.send(RequestEvent(65524, 7, 1, 1))
    frame = bytes(wire.data)
    assert frame == bytes.fromhex("fd06000000ffbf9c0100" + "f4ff07000101" + "939c")
    crc = x25crc(frame[1:16])
    crc.accumulate([33])
    assert crc.crc == struct.unpack("<H", frame[16:])[0] == 0x9C93
    assert struct.unpack("<HHBB", frame[10:16]) == (65524, 7, 1, 1)


def test_current_event_sequence_decoder():
    # a frame PX4 SIH sent (flags 0 and the sequence's high byte truncated): sequence 4
    assert current_sequence(parse(bytes.fromhex("fd0100000301019b010004ea7a"))) == (4, 0)
    frame = current_sequence_frame(0x1234, 1)
    assert frame[1] == 3 and current_sequence(parse(frame)) == (0x1234, 1)
    with pytest.raises(ValueError, match="CURRENT_EVENT_SEQUENCE frame with a bad CRC"):
        current_sequence(mavlink.MAVLink_unknown(411, frame[:-1] + bytes([frame[-1] ^ 1])))


def test_replay_requests_what_px4_still_holds_and_each_gap_once():
    replay, now = EventReplay(), 10.0
    # the first event heard, sequence 100: the 19 before it that PX4's buffer of 20 can hold
    assert replay.on_message(parse(event_frame(demo(5), 6, b"", sequence=100)), EMPTY, now)
    assert replay.take_requests() == [(81, 99)] and replay.requested == 19
    assert replay.take_requests() == []  # once
    assert replay.on_message(parse(event_frame(demo(5), 6, b"", sequence=101)), EMPTY, now)
    assert replay.take_requests() == []  # no gap
    assert replay.on_message(parse(event_frame(demo(5), 3, b"\x04", sequence=104)), EMPTY, now)
    assert replay.take_requests() == [(102, 103)]  # the gap
    # a replay of 102: kept, not live, counted once; a duplicate is dropped
    old = parse(event_frame(demo(5), 2, b"\x02", sequence=102))
    assert not replay.on_message(old, EMPTY, now) and replay.replayed == 1
    assert not replay.on_message(old, EMPTY, now) and replay.replayed == 1
    assert [t[:8] for t in replay.texts()] == ["info: PX", "info: PX", "critical", "error: P"]
    # PX4 says 81..99 and 103 are gone: nothing is awaited any more, nothing asked again
    assert replay.awaiting(now)
    for sequence in [*range(81, 100), 103]:
        error = struct.pack("<HHBBB", sequence, 102, 255, 191, 0)
        assert not replay.on_message(parse(px4_frame(413, error, 77)), EMPTY, now)
    assert not replay.awaiting(now) and replay.take_requests() == []
    # CURRENT_EVENT_SEQUENCE 300: the newest itself is missed too, at most 20 back
    assert not replay.on_message(parse(current_sequence_frame(300)), EMPTY, now)
    assert replay.take_requests() == [(281, 300)] and replay.requested == 19 + 2 + 20
    assert not replay.awaiting(now + REPLY_WAIT_S)  # unanswered requests are not awaited


def test_replay_wraps_around_and_starts_over_on_reset():
    replay = EventReplay()
    replay.on_message(parse(current_sequence_frame(7)), EMPTY, 0.0)
    assert replay.take_requests() == [(65524, 7)]  # 65524 .. 65535, 0 .. 7
    replay.on_message(parse(current_sequence_frame(9, flags=1)), EMPTY, 0.0)  # a reboot
    assert replay.take_requests() == [(65526, 9)]


class ScriptedPX4:
    """A PX4 (1/1) whose buffer holds the events sent before fly listened: sequence 5 (info)
    and 7 (error: the failing check); it answers REQUEST_EVENT from it (RESPONSE_EVENT_ERROR
    for a sequence it does not hold) and refuses to arm with the denial, sequence 8."""

    CHECK = (0x01000007, 3, b"\x09")
    DENIAL = (0x01000008, 2, b"")

    def __init__(self) -> None:
        self.buffer = {5: (0x01000005, 6, b""), 7: self.CHECK}
        self.requests: list[tuple[int, int, int, int]] = []
        self.frames: list[bytes] = [current_sequence_frame(7)]
        wire = _Wire()
        self._mav, self._wire = mavlink.MAVLink(wire, srcSystem=1, srcComponent=1), wire
        self._parser = mavlink.MAVLink(None)

    def hear(self, frame: bytes) -> None:
        for msg in self._parser.parse_buffer(frame) or []:
            if msg.get_type() == "UNKNOWN_412":
                raw = bytes(msg.get_msgbuf())
                crc = x25crc(raw[1:16])
                crc.accumulate([33])
                assert raw[1] == 6 and crc.crc == struct.unpack("<H", raw[16:18])[0]
                first, last, system, component = struct.unpack("<HHBB", raw[10:16])
                self.requests.append((first, last, system, component))
                for k in range((last - first) % 65536 + 1):
                    self._replay((first + k) % 65536)
            elif msg.get_type() == "COMMAND_LONG":
                self._mav.send(self._mav.command_ack_encode(msg.command, 2, 0, 0, 255, 191))
                self.frames += [bytes(self._wire.data), event_frame(*self.DENIAL, sequence=8)]
                self._wire.data.clear()

    def _replay(self, sequence: int) -> None:
        if sequence in self.buffer:
            self.frames.append(event_frame(*self.buffer[sequence], sequence=sequence))
        else:  # common.xml RESPONSE_EVENT_ERROR <HHBBB, CRC extra 77: oldest held is 5
            self.frames.append(px4_frame(413, struct.pack("<HHBBB", sequence, 5, 255, 191, 0), 77))


class ScriptedLink:
    """The surface of a Link an Exchange uses, wired to a :class:`ScriptedPX4`."""

    def __init__(self, vehicle: ScriptedPX4) -> None:
        self.vehicle, self._wire = vehicle, _Wire()
        self.mav = mavlink.MAVLink(self._wire, srcSystem=255, srcComponent=191)
        self._parser = mavlink.MAVLink(None)

    def pin_peer(self, system: int, component: int) -> bool:
        return True

    def wait(self, timeout_s: float) -> bool:
        return bool(self.vehicle.frames)

    def recv(self) -> list[tuple[float, object]]:
        frames, self.vehicle.frames = self.vehicle.frames, []
        return [(time.monotonic(), m) for f in frames for m in self._parser.parse_buffer(f) or []]

    def send(self, msg: object) -> None:
        self.mav.send(msg)
        self.vehicle.hear(bytes(self._wire.data))
        self._wire.data.clear()


class _Stream:
    def idle(self) -> None:
        pass


def test_a_refusal_names_the_check_failed_before_fly_listened():
    """Event 7 (the failing check) was sent before fly connected; CURRENT_EVENT_SEQUENCE 7
    makes fly request up to 7, the vehicle replays it, and the refusal line names it with
    the denial (8), which is the only event that reaches the view's texts."""
    vehicle = ScriptedPX4()
    link = ScriptedLink(vehicle)
    view = VehicleView(system=1, component=1, personality=PX4, custom_mode=PX4_OFFBOARD << 16)
    exchange = Exchange(link, view, Commander(link, view, 0.5, 3), StateAssembler(), Timesync())  # type: ignore[arg-type]
    ground = GroundSequence(exchange, _Stream(), prestream_s=0.0)  # type: ignore[arg-type]
    exchange.pump(0.0)  # CURRENT_EVENT_SEQUENCE 7: the request, answered at once
    assert vehicle.requests == [(65524, 7, 1, 1)]
    exchange.pump(0.0)  # the replays (5, 7) and 18 RESPONSE_EVENT_ERRORs
    assert exchange.replay.replayed == 2 and not exchange.replay.awaiting(time.monotonic())
    assert len(view.texts) == 0  # replays are not news
    sample = types.SimpleNamespace(stamp_s=0.0)
    assert ground.step(None, sample, Phase.PRESTREAM, time.monotonic()).kind == Kind.ARM_REQUESTED
    exchange.pump(0.0)  # COMMAND_ACK DENIED, then the denial event
    event = ground.step(None, sample, Phase.ARM, time.monotonic())
    assert event.kind == Kind.ABORTED and event.code == 2 and event.outcome == "refused"
    assert event.text == (
        "vehicle refused to arm: MAV_CMD_COMPONENT_ARM_DISARM rejected (DENIED) "
        "(error: PX4 event 0x01000007 (component 1, sub-id 7), arguments 09; "
        "critical: PX4 event 0x01000008 (component 1, sub-id 8), arguments (all zero))"
    )
    assert list(view.texts) == [
        "critical: PX4 event 0x01000008 (component 1, sub-id 8), arguments (all zero)"
    ]
    assert vehicle.requests == [(65524, 7, 1, 1)]  # asked once
