"""The dashboard's guards: the control token, the Origin check, and paths kept inside a folder."""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from pathlib import Path

#: The only hosts the server binds without ``--host``.
LOOPBACK = "127.0.0.1"


def new_token() -> str:
    """A fresh random control token (printed at start-up, never stored)."""
    return secrets.token_urlsafe(24)


def token_matches(expected: str, given: str | None) -> bool:
    """True when ``given`` is the token; compared in constant time."""
    if given is None:
        return False
    return hmac.compare_digest(expected.encode(), given.encode())


def bearer(header: str | None) -> str | None:
    """The token of an ``Authorization: Bearer TOKEN`` header."""
    if header is None:
        return None
    scheme, _, value = header.partition(" ")
    return value.strip() if scheme.lower() == "bearer" and value.strip() else None


def origin_allowed(origin: str | None, host_header: str | None) -> bool:
    """True for no Origin (not a browser's cross-site request) or the page's own origin."""
    if origin is None:
        return True
    if host_header is None:
        return False
    return origin in (f"http://{host_header}", f"https://{host_header}")


def is_loopback(host: str) -> bool:
    """True for 127.0.0.0/8, ::1 and ``localhost``."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def inside(root: Path, name: str) -> Path | None:
    """``root/name`` when it is a file inside ``root`` (no ``..``, no absolute path, no link out)."""
    if not name or len(name) > 1024 or "\x00" in name or Path(name).is_absolute():
        return None
    try:
        base = root.resolve()
        candidate = (base / name).resolve()
        if candidate == base or base not in candidate.parents or not candidate.is_file():
            return None
    except OSError:  # a name too long for the file system, a loop of links, no permission
        return None
    return candidate
