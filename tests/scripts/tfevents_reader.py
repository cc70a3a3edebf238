#!/usr/bin/env python3
"""An independent reader of TensorBoard event files, for tests: its own CRC-32C (bitwise,
from the polynomial) and its own protobuf wire decoding, sharing no code with obs/.

  tfevents_reader.py RUN_DIR     # checks RUN_DIR/events.out.tfevents.* against metrics.csv

Every record's length CRC and data CRC are checked, the first record must be the file version
"brain.Event:2", and every scalar of every later event is decoded. The scalars must be those of
metrics.csv, row for row and column for column (as float32), at step = env_steps.
Exit 0 when all holds; 1 with the first difference otherwise.
"""
import csv
import glob
import math
import struct
import sys


def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


def masked(crc):
    return ((((crc >> 15) | (crc << 17)) & 0xFFFFFFFF) + 0xA282EAD8) & 0xFFFFFFFF


def records(blob):
    off, n = 0, 0
    while off < len(blob):
        if len(blob) - off < 12:
            raise ValueError(f"record {n}: truncated header at byte {off}")
        (length,) = struct.unpack_from("<Q", blob, off)
        (len_crc,) = struct.unpack_from("<I", blob, off + 8)
        if masked(crc32c(blob[off:off + 8])) != len_crc:
            raise ValueError(f"record {n}: length CRC mismatch at byte {off}")
        data = blob[off + 12:off + 12 + length]
        if len(data) != length or len(blob) < off + 16 + length:
            raise ValueError(f"record {n}: truncated data at byte {off}")
        (data_crc,) = struct.unpack_from("<I", blob, off + 12 + length)
        if masked(crc32c(data)) != data_crc:
            raise ValueError(f"record {n}: data CRC mismatch at byte {off}")
        yield data
        off += 16 + length
        n += 1


def varint(buf, i):
    shift = v = 0
    while True:
        b = buf[i]
        i += 1
        v |= (b & 0x7F) << shift
        if b < 0x80:
            return v, i
        shift += 7


def fields(buf):
    """(field number, wire type, value) for each field of a message."""
    i = 0
    while i < len(buf):
        key, i = varint(buf, i)
        num, wt = key >> 3, key & 7
        if wt == 0:
            v, i = varint(buf, i)
        elif wt == 1:
            v, i = buf[i:i + 8], i + 8
        elif wt == 2:
            n, i = varint(buf, i)
            v, i = buf[i:i + n], i + n
        elif wt == 5:
            v, i = buf[i:i + 4], i + 4
        else:
            raise ValueError(f"unsupported wire type {wt}")
        yield num, wt, v


def decode_event(buf):
    ev = {"wall_time": None, "step": 0, "file_version": None, "scalars": []}
    for num, wt, v in fields(buf):
        if num == 1 and wt == 1:
            ev["wall_time"] = struct.unpack("<d", v)[0]
        elif num == 2 and wt == 0:
            ev["step"] = v
        elif num == 3 and wt == 2:
            ev["file_version"] = v.decode()
        elif num == 5 and wt == 2:  # Summary
            for n2, w2, value in fields(v):
                if n2 != 1 or w2 != 2:
                    continue
                tag, simple = None, None
                for n3, w3, x in fields(value):
                    if n3 == 1 and w3 == 2:
                        tag = x.decode()
                    elif n3 == 2 and w3 == 5:
                        simple = struct.unpack("<f", x)[0]
                ev["scalars"].append((tag, simple))
    return ev


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def main():
    run = sys.argv[1]
    files = sorted(glob.glob(run + "/events.out.tfevents.*"))
    if len(files) != 1:
        sys.exit(f"expected one event file in {run}, found {len(files)}")
    events = [decode_event(r) for r in records(open(files[0], "rb").read())]
    if not events or events[0]["file_version"] != "brain.Event:2":
        sys.exit("first record is not file_version brain.Event:2")
    rows = list(csv.DictReader(open(run + "/metrics.csv")))
    scalar_events = events[1:]
    if len(scalar_events) != len(rows) or not rows:
        sys.exit(f"{len(scalar_events)} scalar events against {len(rows)} metrics.csv rows")
    for k, (ev, row) in enumerate(zip(scalar_events, rows)):
        if ev["step"] != int(row["env_steps"]):
            sys.exit(f"event {k}: step {ev['step']} != env_steps {row['env_steps']}")
        got = dict(ev["scalars"])
        if list(got) != list(row):
            sys.exit(f"event {k}: tags {list(got)} != csv columns {list(row)}")
        for tag, value in got.items():
            want = f32(float(row[tag]))
            if math.isnan(want) or math.isnan(value):
                if not (math.isnan(want) and math.isnan(value)):
                    sys.exit(f"event {k}: {tag} = {value} != csv {row[tag]}")
                continue
            # The csv prints 3-6 decimals; the event holds the float32 of the unrounded value.
            if abs(value - want) > 1e-3 * max(1.0, abs(want)):
                sys.exit(f"event {k}: {tag} = {value} != csv {row[tag]}")
    print(f"tfevents_reader: {len(rows)} events, {len(rows[0])} scalars each, all CRCs valid, "
          f"equal to metrics.csv")


if __name__ == "__main__":
    main()
