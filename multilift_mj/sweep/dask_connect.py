"""Reaching a Dask scheduler fails fast (issue 32): `check_scheduler` resolves
``--scheduler`` (an address, or a scheduler file that must hold one) and, for a
``tcp://`` address, opens the connection itself and waits for the scheduler's
handshake, each within `connect_timeout_s` — so nothing listening, a server that is
not Dask's (an HTTP server sends nothing; an SSH one a banner that is no Dask frame),
a corrupt or missing scheduler file are each one line (ConfigError, exit 2) in seconds,
before the sweep takes its folder's lock or writes anything. Ctrl-C is honoured
throughout (plain sockets in the main thread).

The timeout is ``MULTILIFT_DASK_CONNECT_TIMEOUT_S`` (seconds, default 5); it bounds the
TCP connection, the handshake and Dask's own `Client(timeout=...)` alike.
"""

from __future__ import annotations

import json
import math
import os
import socket
import struct
from urllib.parse import urlsplit

from multilift_mj.config import ConfigError

#: Environment variable of the connect timeout, s.
TIMEOUT_ENV = "MULTILIFT_DASK_CONNECT_TIMEOUT_S"
#: Default connect timeout, s: a scheduler on a cluster's network answers in milliseconds.
DEFAULT_TIMEOUT_S = 5.0
#: A Dask message opens with its frames' total size (uint64, little-endian); a handshake
#: is a few hundred bytes: anything above this is not Dask speaking.
MAX_HANDSHAKE_BYTES = 1 << 24


def connect_timeout_s() -> float:
    """The connect timeout, s (`TIMEOUT_ENV`; ConfigError for a value outside (0, 600])."""
    text = os.environ.get(TIMEOUT_ENV, "").strip()
    if not text:
        return DEFAULT_TIMEOUT_S
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and 0.0 < v <= 600.0):
        raise ConfigError(f"${TIMEOUT_ENV} = {text!r}: must be a number of seconds in (0, 600]")
    return v


def resolve_scheduler(scheduler: str) -> str:
    """The scheduler's address: `scheduler` itself, or the "address" of the scheduler file
    it names (`dask scheduler --scheduler-file FILE`)."""
    if os.path.isfile(scheduler):
        try:
            info = json.loads(open(scheduler, encoding="utf-8").read())
        except (OSError, UnicodeDecodeError, ValueError) as e:
            raise ConfigError(
                f"--scheduler {scheduler}: not a Dask scheduler file ({type(e).__name__}: {e})"
            ) from None
        address = info.get("address") if isinstance(info, dict) else None
        if not isinstance(address, str) or "://" not in address:
            raise ConfigError(
                f'--scheduler {scheduler}: not a Dask scheduler file (no "address" like tcp://host:8786)'
            )
        return address
    if "://" not in scheduler:
        raise ConfigError(
            f"--scheduler {scheduler}: no such scheduler file, "
            "and not an address like tcp://host:8786 (or 'local')"
        )
    return scheduler


def _host_port(address: str, scheduler: str) -> tuple[str, int]:
    parts = urlsplit(address)
    try:
        port = parts.port
    except ValueError:
        port = None
    if not parts.hostname or port is None:
        raise ConfigError(
            f"--scheduler {scheduler}: {address!r} names no host and port (expected tcp://host:8786)"
        )
    return parts.hostname, port


def probe_handshake(address: str, scheduler: str, timeout_s: float) -> None:
    """ConfigError unless a tcp:// `address` accepts a connection and opens with a Dask
    frame header within `timeout_s` (other protocols are left to Dask's own timeout)."""
    if not address.startswith("tcp://"):
        return
    host, port = _host_port(address, scheduler)
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as s:
            head = b""
            while len(head) < 8:
                chunk = s.recv(8 - len(head))
                if not chunk:
                    raise ConfigError(
                        f"--scheduler {scheduler}: {address} closed the connection "
                        "without a Dask handshake (not a Dask scheduler?)"
                    )
                head += chunk
    except socket.timeout:
        raise ConfigError(
            f"--scheduler {scheduler}: no Dask scheduler answered at {address} within {timeout_s:g} s "
            f"(not a Dask scheduler, or unreachable; ${TIMEOUT_ENV} sets the wait)"
        ) from None
    except OSError as e:
        raise ConfigError(
            f"--scheduler {scheduler}: cannot connect to {address} ({e.strerror or type(e).__name__})"
        ) from None
    (n,) = struct.unpack("<Q", head)
    if not 0 < n <= MAX_HANDSHAKE_BYTES:
        raise ConfigError(
            f"--scheduler {scheduler}: {address} does not speak Dask's protocol "
            f"(its first bytes are {head!r})"
        )


def check_scheduler(scheduler: str | None) -> tuple[str, float]:
    """(the address, the connect timeout) of a reachable Dask scheduler; ConfigError in
    seconds otherwise (module docstring). None or "local" (no remote scheduler): ("", timeout)."""
    timeout = connect_timeout_s()
    if not scheduler or scheduler == "local":
        return "", timeout
    address = resolve_scheduler(scheduler)
    probe_handshake(address, scheduler, timeout)
    return address, timeout
