"""The one connection-string grammar (mcopter_offboard/connection.py) of fly and mcopter-sim."""

from __future__ import annotations

import pytest

from mcopter_offboard.connection import ConnectionStringError, check_connection, parse_connection
from mcopter_offboard.offboard.errors import ConnectionStringError as FlyError
from mcopter_offboard.offboard.link.mav import parse_connection as fly_parse

#: (string, kind, url, baud) both accept, exactly as pymavlink opens them
BOTH = [
    ("udpin:127.0.0.1:14540", "udpin", "udpin:127.0.0.1:14540", 0),
    ("udp:127.0.0.1:0", "udpin", "udpin:127.0.0.1:0", 0),
    ("tcpin:0.0.0.0:0", "tcpin", "tcpin:0.0.0.0:0", 0),
    ("udpout:localhost:65535", "udpout", "udpout:localhost:65535", 0),
    ("tcp:sitl-host_1.local:5760", "tcp", "tcp:sitl-host_1.local:5760", 0),
    ("/dev/ttyUSB0", "serial", "/dev/ttyUSB0", 115200),
    ("/dev/ttyUSB0,921600", "serial", "/dev/ttyUSB0", 921600),
]
#: fly opens device and baud apart: these only it takes
FLY_ONLY = [("serial:/dev/ttyACM0:57600", 57600), ("/dev/ttyS1:57600", 57600), ("COM4,9600", 9600)]
#: (string, reason) neither takes
NEITHER = [
    ("udpout:127.0.0.1:99999", "port 99999 out of range 0-65535"),
    ("tcp:127.0.0.1:0", "port 0 only listens (udpin/tcpin); tcp needs 1-65535"),
    ("udpin:14540", "expected udpin:HOST:PORT"),
    ("udpin:bad host:1", "expected udpin:HOST:PORT"),
    ("/dev/ttyUSB0,fast", "expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:"),
    ("/dev/ttyUSB0,0", "expected udpin:HOST:PORT"),
    ("bogus:foo", "expected udpin:HOST:PORT"),
    ("", "expected udpin:HOST:PORT"),
]


@pytest.mark.parametrize(("text", "kind", "url", "baud"), BOTH)
def test_both_accept_what_pymavlink_opens_as_given(
    text: str, kind: str, url: str, baud: int
) -> None:
    spec = parse_connection(text)
    assert (spec.kind, spec.url, spec.baud, spec.as_given) == (kind, url, baud, True)
    assert check_connection(text) is None and fly_parse(f"  {text} ") == spec


@pytest.mark.parametrize(("text", "baud"), FLY_ONLY)
def test_fly_also_takes_serial_forms_it_opens_apart(text: str, baud: int) -> None:
    spec = fly_parse(text)
    assert spec.kind == "serial" and spec.baud == baud and not spec.as_given
    assert check_connection(text) == (
        f"--mavlink {text!r}: expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, "
        "tcpin:HOST:PORT (udp:HOST:PORT = udpin) or a serial device /dev/NAME[,BAUD]"
    )


@pytest.mark.parametrize(("text", "reason"), NEITHER)
def test_neither_takes_a_bad_string_and_both_say_why_alike(text: str, reason: str) -> None:
    with pytest.raises(ConnectionStringError) as exc:
        parse_connection(text)
    assert str(exc.value).startswith(reason)
    assert check_connection(text, "--connect") == f"--connect {text!r}: {exc.value}"
    with pytest.raises(FlyError, match="bad connection string") as fly:
        fly_parse(text)
    assert str(fly.value).startswith(f"bad connection string {text!r}: {exc.value}")
