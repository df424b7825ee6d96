"""The connection-string grammar of both packages: what ``fly --connect`` and
``mcopter-sim --mavlink`` accept (pymavlink's own forms; one parser, one set of messages).

- ``udpin:HOST:PORT`` / ``udp:HOST:PORT`` (the same) and ``tcpin:HOST:PORT`` listen; port 0
  listens on any free port;
- ``udpout:HOST:PORT`` and ``tcp:HOST:PORT`` send to a port 1-65535;
- a serial device: ``/dev/NAME[,BAUD]`` (what pymavlink opens as given), or, for ``fly``
  only (it opens the device and the baud rate apart), ``COMn[,BAUD]``,
  ``/dev/NAME:BAUD`` and ``serial:DEVICE:BAUD``; 115200 baud unless given.

HOST is a name or an address of letters, digits, ``_``, ``.`` and ``-``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

LISTEN = ("udpin", "udp", "tcpin")
SEND = ("udpout", "tcp")
FORMS = (
    "udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT (udp:HOST:PORT = "
    "udpin) or a serial device /dev/NAME[,BAUD]"
)
#: the serial forms ``fly`` accepts beyond :data:`FORMS`
MORE_SERIAL_FORMS = "COMn[,BAUD], /dev/NAME:BAUD, serial:DEVICE:BAUD"
DEFAULT_BAUD = 115200

_HOST = re.compile(r"[A-Za-z0-9_.\-]+")
_SERIAL = re.compile(r"(?P<device>/dev/[^:,]+|COM[0-9]+)(?:(?P<sep>[,:])(?P<baud>[1-9][0-9]*))?")


class ConnectionStringError(ValueError):
    """A connection string outside the grammar; the message says what was expected."""


@dataclass(frozen=True, slots=True)
class ConnectionSpec:
    """A valid connection string: ``kind`` (udpin, udpout, tcpin, tcp, serial) and either
    host/port or device/baud; ``as_given``: pymavlink opens the string itself as it is."""

    kind: str
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 0
    as_given: bool = True

    @property
    def url(self) -> str:
        """The string handed to ``mavutil.mavlink_connection`` (a serial device: its path;
        the baud rate goes apart)."""
        if self.kind == "serial":
            return self.device
        return f"{self.kind}:{self.host}:{self.port}"


def parse_connection(text: str) -> ConnectionSpec:
    """``text`` as a :class:`ConnectionSpec`; raises :class:`ConnectionStringError` naming
    what was expected."""
    scheme, sep, rest = text.partition(":")
    if sep and scheme in LISTEN + SEND:
        host, sep, port = rest.rpartition(":")
        if not (sep and _HOST.fullmatch(host) and re.fullmatch(r"[0-9]+", port)):
            raise ConnectionStringError(f"expected {scheme}:HOST:PORT")
        number = int(port)
        if number > 65535:
            raise ConnectionStringError(f"port {number} out of range 0-65535")
        if number == 0 and scheme in SEND:
            raise ConnectionStringError(
                f"port 0 only listens (udpin/tcpin); {scheme} needs 1-65535"
            )
        return ConnectionSpec("udpin" if scheme == "udp" else scheme, host=host, port=number)
    body = text.removeprefix("serial:")
    match = _SERIAL.fullmatch(body)
    if match is None or (body != text and match["sep"] != ":"):
        raise ConnectionStringError(f"expected {FORMS}")
    as_given = body == text and match["sep"] != ":" and match["device"].startswith("/dev/")
    baud = int(match["baud"]) if match["baud"] else DEFAULT_BAUD
    return ConnectionSpec("serial", device=match["device"], baud=baud, as_given=as_given)


def check_connection(text: str, option: str = "--mavlink") -> str | None:
    """Why pymavlink cannot open ``text`` as it is (the simulator's check; None: it can),
    as ``<option> '<text>': <reason>``."""
    try:
        spec = parse_connection(text)
    except ConnectionStringError as exc:
        return f"{option} {text!r}: {exc}"
    if not spec.as_given:
        return f"{option} {text!r}: expected {FORMS}"
    return None
