"""The header of a run's policy export (policy.rmpol, docs/policy-export.md) in pure Python:
the game and each agent's name and side, for reports that need to know which agent is on
which team. The frame is checked (magic, version, length, SHA-256); tensors are skipped."""
import hashlib
import struct


def _wire(buf):
    """(field number, value) pairs of a protobuf message: varints as int, the rest as bytes."""
    pos = 0

    def varint():
        nonlocal pos
        value = shift = 0
        while True:
            byte = buf[pos]
            pos += 1
            value |= (byte & 0x7F) << shift
            shift += 7
            if not byte & 0x80:
                return value
    while pos < len(buf):
        key = varint()
        if key & 7 == 0:
            yield key >> 3, varint()
        elif key & 7 == 2:
            size = varint()
            yield key >> 3, buf[pos:pos + size]
            pos += size
        else:
            raise ValueError(f"policy export: wire type {key & 7} is not used by the format")


def read_header(path):
    """{"scenario": str, "agents": [{"name", "adversary"}]}; ValueError naming the fault."""
    data = open(path, "rb").read()
    if len(data) < 52 or data[:8] != b"RMARLPOL":
        raise ValueError(f"{path}: not a policy export")
    version, size = struct.unpack_from("<IQ", data, 8)
    if version != 1 or size != len(data) - 52:
        raise ValueError(f"{path}: version {version}, payload {size} of {len(data) - 52} bytes")
    if hashlib.sha256(data[52:]).digest() != data[20:52]:
        raise ValueError(f"{path}: the payload's SHA-256 does not match (corrupt)")
    header = {"scenario": "", "agents": []}
    for number, value in _wire(data[52:]):
        if number == 2:
            header["scenario"] = value.decode()
        elif number == 5:
            fields = dict(_wire(value))
            header["agents"].append({"name": fields.get(1, b"").decode(),
                                     "adversary": bool(fields.get(2, 0))})
    return header
