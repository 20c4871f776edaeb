"""Loopback-only ROS 2 networking: the environment, the Fast DDS profile, socket inspection.

What rmw_fastrtps_cpp 9.3 (Kilted) does, measured on this stack (docs/ros.md): with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` it appends its own UDPv4 transport with no
interface restriction to whatever the XML profile declares, so the process holds send sockets
bound to 0.0.0.0 and to every interface address even though it only sends to 127.0.0.1. With
``SYSTEM_DEFAULT`` the rmw leaves transports and discovery to the profile, and the profile below
(UDPv4 on 127.0.0.1 only, no built-in transports, unicast discovery to initial peers on
127.0.0.1) binds every socket to 127.0.0.1. ``SYSTEM_DEFAULT`` plus this profile is therefore
the loopback default; LOCALHOST stays selectable.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, MutableMapping
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

from planhrc.errors import InvalidValueError

LOOPBACK = "127.0.0.1"
PROFILE_NAME = "planhrc_loopback"

#: Participants one host can hold per domain (Fast DDS probes this many initial-peer ports).
MAX_PARTICIPANTS = 32

#: Unicast discovery finds a participant that joins later only at the next announcement of
#: the ones already there (Fast DDS's default period is 3 s); on loopback announcing every
#: half second costs nothing and makes start-up and driver restarts quick.
ANNOUNCE_NS = 500_000_000
LEASE_S = 10

PROFILE_XML = f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- planhrc: Fast DDS restricted to the loopback interface (docs/ros.md). -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>{PROFILE_NAME}_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>{LOOPBACK}</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>{MAX_PARTICIPANTS}</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="{PROFILE_NAME}" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>{LEASE_S}</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>{ANNOUNCE_NS}</nanosec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>{LOOPBACK}</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>{LOOPBACK}</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>{LOOPBACK}</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <userTransports>
          <transport_id>{PROFILE_NAME}_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
"""


class DiscoveryRange(StrEnum):
    """Values of ROS_AUTOMATIC_DISCOVERY_RANGE that planhrc accepts."""

    SYSTEM_DEFAULT = "SYSTEM_DEFAULT"
    LOCALHOST = "LOCALHOST"
    SUBNET = "SUBNET"
    OFF = "OFF"


@dataclass(frozen=True)
class NetworkSettings:
    """How the nodes reach each other: domain id, discovery range, the loopback profile or not."""

    domain_id: int = 0
    discovery: DiscoveryRange = DiscoveryRange.SYSTEM_DEFAULT
    loopback: bool = True
    profile: Path | None = None

    def __post_init__(self) -> None:
        # ROS 2 domain ids 0..232 map to valid UDP ports on every platform (REP 2005 notes).
        if not 0 <= self.domain_id <= 232:
            raise InvalidValueError(f"ROS_DOMAIN_ID must be in 0..232, got {self.domain_id}")


def write_profile(directory: Path | None = None) -> Path:
    """Write the loopback profile (content-addressed, so concurrent writers agree) and return it."""
    base = directory or Path(tempfile.gettempdir()) / f"planhrc-ros-{os.getuid()}"
    base.mkdir(parents=True, exist_ok=True)
    path = base / "fastdds_loopback.xml"
    if not path.exists() or path.read_text(encoding="utf-8") != PROFILE_XML:
        fd, tmp = tempfile.mkstemp(dir=base, suffix=".xml")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(PROFILE_XML)
        os.replace(tmp, path)
    return path


def configure(env: MutableMapping[str, str], settings: NetworkSettings) -> MutableMapping[str, str]:
    """Put the settings into an environment; must run before rclpy loads in that process."""
    env["ROS_DOMAIN_ID"] = str(settings.domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = settings.discovery.value
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    if settings.loopback:
        profile = settings.profile or write_profile()
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(profile)
        # Read by Fast DDS 2.x-era tools; the rmw warns when it is set, so only set the new name
        # unless the legacy one is already present (then make it agree).
        if "FASTRTPS_DEFAULT_PROFILES_FILE" in env:
            env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
        env.pop("ROS_STATIC_PEERS", None)
        env.pop("ROS_DISCOVERY_SERVER", None)
    return env


@dataclass(frozen=True)
class Socket:
    """One IP socket a process holds: protocol, local and remote address, kernel state."""

    protocol: str
    local: tuple[str, int]
    remote: tuple[str, int]
    state: str

    @property
    def loopback(self) -> bool:
        """True when bound to a loopback address (127.0.0.0/8 or ::1), never a wildcard."""
        host = self.local[0]
        return host.startswith("127.") or host == "::1"

    def describe(self) -> str:
        """``udp 127.0.0.1:7410``."""
        remote = f" -> {self.remote[0]}:{self.remote[1]}" if self.remote[1] else ""
        return f"{self.protocol} {self.local[0]}:{self.local[1]}{remote}"


_TCP_STATES = {"01": "ESTABLISHED", "0A": "LISTEN", "06": "TIME_WAIT", "07": "CLOSE"}


def _ipv4(hex_addr: str) -> str:
    raw = bytes.fromhex(hex_addr)
    return ".".join(str(b) for b in reversed(raw))


def _ipv6(hex_addr: str) -> str:
    import ipaddress

    raw = bytes.fromhex(hex_addr)
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))
    return str(ipaddress.IPv6Address(words))


def _endpoint(text: str, v6: bool) -> tuple[str, int]:
    addr, port = text.split(":")
    return (_ipv6(addr) if v6 else _ipv4(addr), int(port, 16))


def _socket_inodes(pid: int) -> set[str]:
    inodes = set()
    fd_dir = Path(f"/proc/{pid}/fd")
    for fd in fd_dir.iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    return inodes


def process_sockets(pid: int) -> list[Socket]:
    """Every UDP and TCP socket (v4 and v6) a live process holds, read from /proc."""
    inodes = _socket_inodes(pid)
    found: list[Socket] = []
    for proto in ("udp", "tcp", "udp6", "tcp6"):
        table = Path(f"/proc/{pid}/net/{proto}")
        if not table.exists():
            continue
        v6 = proto.endswith("6")
        for line in table.read_text().splitlines()[1:]:
            cols = line.split()
            if len(cols) < 10 or cols[9] not in inodes:
                continue
            state = _TCP_STATES.get(cols[3], cols[3]) if proto.startswith("tcp") else "-"
            found.append(Socket(proto, _endpoint(cols[1], v6), _endpoint(cols[2], v6), state))
    return found


def listening(pid: int) -> list[tuple[str, int]]:
    """The (address, port) of every TCP socket (v4 and v6) a live process listens on."""
    return [
        s.local
        for s in process_sockets(pid)
        if s.protocol.startswith("tcp") and s.state == "LISTEN"
    ]


def off_loopback(sockets: Iterable[Socket]) -> list[Socket]:
    """The sockets that could carry a packet off the host (bound to a wildcard or an interface)."""
    return [s for s in sockets if not s.loopback]
