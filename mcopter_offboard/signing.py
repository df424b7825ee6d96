"""The MAVLink 2 signing key of a link, from a file or an environment variable.

Shared by ``mcopter-offboard fly`` and ``mcopter-sim`` (a bottom layer: it imports nothing
of either), so that both read a key the same way.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path


class SigningKeyError(ValueError):
    """The named key source is missing, unreadable or empty (one line)."""


def load_signing_key(*, key_file: str | None = None, key_env: str | None = None) -> bytes | None:
    """The 32-byte MAVLink 2 signing key, from a file or an environment variable.

    The source holds either 64 hexadecimal digits (the key itself), 32 raw bytes (file only)
    or a passphrase, whose SHA-256 is the key (as MAVProxy's ``signing setup``). None when
    neither is given; :class:`SigningKeyError` if the named source is missing or empty.
    """
    if key_file is not None and key_env is not None:
        raise SigningKeyError("give the signing key by file or by environment variable, not both")
    if key_file is not None:
        try:
            raw = Path(key_file).read_bytes()
        except OSError as exc:
            raise SigningKeyError(f"signing key file {key_file}: {exc.strerror or exc}") from None
        if len(raw) == 32:
            return raw
        text = raw.decode("utf-8", errors="replace").strip()
        source = f"signing key file {key_file}"
    elif key_env is not None:
        text = os.environ.get(key_env, "").strip()
        source = f"environment variable {key_env}"
    else:
        return None
    if not text:
        raise SigningKeyError(f"{source} is empty or unset")
    if re.fullmatch(r"[0-9a-fA-F]{64}", text):
        return bytes.fromhex(text)
    return hashlib.sha256(text.encode("utf-8")).digest()
