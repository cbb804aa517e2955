"""The robot side of `vfkit serve` in Python, with the standard library only (socket, struct,
zlib's CRC-32). docs/protocol.md is the normative layout; this module follows it field by field.

    from vfkit_client import Client
    client = Client(("127.0.0.1", 47000))
    command = client.cycle(q, wrench)      # None: no answer in time (hold)
    if command and command.link == "ok":
        q = command.q_next

Every state is numbered and stamped (time.monotonic_ns); the first, and the first after a lost
answer or the server's timeout hold, carries the sync flag (the handshake of docs/serve.md).
"""

import socket
import struct
import time
import zlib
from dataclasses import dataclass, field

MAGIC = b"VFKP"
VERSION = 1
TYPE_STATE, TYPE_COMMAND = 1, 2
FLAG_SYNC = 1  # state: (re)synchronise
FLAG_SYNCHRONISED = 1  # command: the answer to a sync
UPDATE_POSE, UPDATE_MARGIN = 1, 2

# LinkStatus, by wire value.
LINK_STATUS = ["ok", "late", "missing", "duplicate", "out_of_order", "stale", "q_jump",
               "non_finite", "corrupt", "bad_version", "bad_size", "timeout", "bad_update",
               "not_synchronised"]
# vfkit::CycleStatus, by wire value (255: no cycle ran, the command is a hold).
CYCLE_STATUS = ["ok", "invalid_input", "kinematics_error", "primitive_error", "infeasible",
                "solver_failure", "unsafe_solution"]

_HEADER = struct.Struct("<4sHHIIQQ")  # magic, version, type, length, flags, sequence, stamp_ns


@dataclass
class FixtureUpdate:
    fixture: int
    p_base_fixture: tuple = (0.0, 0.0, 0.0)  # m
    quat_base_fixture: tuple = (1.0, 0.0, 0.0, 0.0)  # w, x, y, z
    margin: float = 0.0  # region units
    flags: int = UPDATE_POSE | UPDATE_MARGIN


@dataclass
class FixtureStatus:
    nominal_error: float
    error_after: float
    true_error: float
    slack: float


@dataclass
class Command:
    sequence: int
    stamp_ns: int
    flags: int
    link: str
    cycle_status: str
    culprit: int
    state_stamp_ns: int
    compute_ns: int
    dq: list
    q_next: list
    feedback_wrench: list
    fixtures: list = field(default_factory=list)


def encode_state(sequence, stamp_ns, q, wrench, flags=0, updates=()):
    """The bytes of a state message."""
    dof, n = len(q), len(updates)
    length = 32 + 8 + 8 * dof + 48 + 72 * n + 4
    body = struct.pack("<HHI", dof, n, 0) + struct.pack(f"<{dof}d", *q) + struct.pack("<6d", *wrench)
    for u in updates:
        body += struct.pack("<HHI3d4dd", u.fixture, u.flags, 0, *u.p_base_fixture,
                            *u.quat_base_fixture, u.margin)
    data = _HEADER.pack(MAGIC, VERSION, TYPE_STATE, length, flags, sequence, stamp_ns) + body
    return data + struct.pack("<I", zlib.crc32(data) & 0xFFFFFFFF)


def decode_command(data):
    """A Command, or None if the datagram is not a valid command of this version."""
    if len(data) < 32 + 24 + 4:
        return None
    magic, version, kind, length, flags, sequence, stamp = _HEADER.unpack_from(data, 0)
    if magic != MAGIC or version != VERSION or kind != TYPE_COMMAND or length != len(data):
        return None
    if struct.unpack_from("<I", data, length - 4)[0] != zlib.crc32(data[:length - 4]) & 0xFFFFFFFF:
        return None
    dof, n, link, cycle, culprit, state_stamp, compute = struct.unpack_from("<HHBBhQI", data, 32)
    if length != 32 + 24 + 16 * dof + 48 + 32 * n + 4:
        return None
    at = 56
    dq = list(struct.unpack_from(f"<{dof}d", data, at))
    q_next = list(struct.unpack_from(f"<{dof}d", data, at + 8 * dof))
    wrench = list(struct.unpack_from("<6d", data, at + 16 * dof))
    at += 16 * dof + 48
    fixtures = [FixtureStatus(*struct.unpack_from("<4d", data, at + 32 * i)) for i in range(n)]
    return Command(sequence, stamp, flags,
                   LINK_STATUS[link] if link < len(LINK_STATUS) else f"unknown({link})",
                   CYCLE_STATUS[cycle] if cycle < len(CYCLE_STATUS) else
                   ("no_cycle" if cycle == 255 else f"unknown({cycle})"),
                   culprit, state_stamp, compute, dq, q_next, wrench, fixtures)


class Client:
    """A UDP client of `vfkit serve`. `server`: (host, port); `timeout`: s to wait per cycle."""

    def __init__(self, server, bind=("127.0.0.1", 0), timeout=0.1):
        self.server = (socket.gethostbyname(server[0]), server[1])
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(bind)
        self.timeout = timeout
        self.sequence = 1
        self.need_sync = True

    def send(self, data):
        self.sock.sendto(data, self.server)

    def receive(self, sequence=None, timeout=None):
        """The next command from the server (answering `sequence`, or a timeout hold), or None."""
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self.sock.settimeout(left)
            try:
                data, sender = self.sock.recvfrom(65536)
            except socket.timeout:
                return None
            if sender != self.server:
                continue
            command = decode_command(data)
            if command and (sequence is None or command.sequence == sequence or
                            command.link == "timeout"):
                return command

    def cycle(self, q, wrench=(0, 0, 0, 0, 0, 0), updates=()):
        """Sends q (rad or m) and the wrench ([F; T] in the input frame, N and N m); returns the
        command, or None if none came within the timeout (hold; the next cycle syncs again)."""
        sequence, self.sequence = self.sequence, self.sequence + 1
        sync = self.need_sync
        self.send(encode_state(sequence, time.monotonic_ns(), q, wrench,
                               FLAG_SYNC if sync else 0, updates))
        command = self.receive(sequence)
        if command is None or command.link == "timeout" or (
                sync and not command.flags & FLAG_SYNCHRONISED):
            self.need_sync = True
        elif sync:
            self.need_sync = False
        return command

    def close(self):
        self.sock.close()
