#!/usr/bin/env python3
"""Writes the seed corpus of the `stitch_table` fuzz target (fuzz/corpus/stitch_table/):
small valid stitched-model tables laid out from docs/stitch-table-format.md alone (an
encoder independent of the Rust writer), and damaged copies of them, each aimed at one
check of the reader (truncated, trailing bytes, bad magic or version, wrong checksum, a
NaN entry, axis values that do not increase or whose spacing overflows, a non-UTF-8
name, an unused axis with a count, a zero mass). Damaged copies other than the checksum
one carry a correct checksum, so that the reader gets past it to the check they are
aimed at.

Usage: python3 fuzz/make_stitch_corpus.py   (rewrites the directory's seed files)
"""
import math
import os
import struct

MAGIC = b"TSSTITCH"
AXIS_VALUES_OFFSET = 280
NAME_BYTES, NAME_PART = 32, 24
AIRSPEED, ALTITUDE, EXTERNAL = 1, 2, 3
RIGID = [("u", "m/s"), ("v", "m/s"), ("w", "m/s"), ("p", "rad/s"), ("q", "rad/s"),
         ("r", "rad/s"), ("phi", "rad"), ("theta", "rad"), ("psi", "rad")]
MASK = (1 << 64) - 1


def fnv1a64_words(b):
    """FNV-1a-64 over 8-byte little-endian words (the format's checksum)."""
    h = 0xCBF29CE484222325
    for i in range(0, len(b) - len(b) % 8, 8):
        (w,) = struct.unpack_from("<Q", b, i)
        h = ((h ^ w) * 0x100000001B3) & MASK
    return h


def text(s, n):
    raw = s.encode()
    assert len(raw) <= n
    return raw + b"\0" * (n - len(raw))


def table(axes, states, inputs, outputs, record):
    """axes: [(kind, name, values)]; record(p, k) gives entry k of point p's record."""
    n_x, n_u, n_y = len(states), len(inputs), len(outputs)
    n_z = n_x + n_u
    record_len = n_z * (1 + n_x + n_y)
    counts = [len(v) for _, _, v in axes]
    n_points = math.prod(counts)
    header = AXIS_VALUES_OFFSET + 8 * sum(counts) + NAME_BYTES * (n_x + n_u + n_y)
    data_offset = (header + 7) // 8 * 8
    b = bytearray(MAGIC)
    b += struct.pack("<6I", 1, len(axes), n_x, n_u, n_y, 9)
    b += struct.pack("<3Q", data_offset, record_len, n_points)
    b += struct.pack("<8d", 1200.0, 900.0, 1100.0, 1800.0, 0.0, -40.0, 0.0, 9.80665)
    pad = 4 - len(axes)
    b += struct.pack("<4I", *[k for k, _, _ in axes], *[0] * pad)
    b += struct.pack("<4I", *counts, *[0] * pad)
    for a in range(4):
        b += text(axes[a][1] if a < len(axes) else "", NAME_BYTES)
    assert len(b) == AXIS_VALUES_OFFSET
    for _, _, values in axes:
        b += struct.pack(f"<{len(values)}d", *values)
    for n, u in states + inputs + outputs:
        b += text(n, NAME_PART) + text(u, NAME_BYTES - NAME_PART)
    b += b"\0" * (data_offset - len(b))
    for p in range(n_points):
        b += struct.pack(f"<{record_len}d", *[record(p, k) for k in range(record_len)])
    b += struct.pack("<Q", fnv1a64_words(b))
    return bytes(b)


def smooth(p, k):
    """Trims and derivatives of moderate size, different at every point and entry."""
    return math.sin(0.37 * k + 1.3 * p) * (1.0 + 0.1 * p)


def reseal(b):
    """The same bytes with the checksum of everything before the last word."""
    b = bytearray(b)
    b[-8:] = struct.pack("<Q", fnv1a64_words(b[:-8]))
    return bytes(b)


def patch(b, offset, packed):
    b = bytearray(b)
    b[offset:offset + len(packed)] = packed
    return bytes(b)


def main():
    rotor = [(f"rotor_speed[{i}]", "rev/s") for i in range(2)]
    rotor_cmd = [(f"rotor_speed_cmd[{i}]", "rev/s") for i in range(2)]
    seeds = {
        # One airspeed axis of two points, two rotors.
        "valid_airspeed": table([(AIRSPEED, "airspeed_mps", [0.0, 20.0])],
                                RIGID + rotor, rotor_cmd, [], smooth),
        # Altitude × tilt × airspeed, one input, outputs (C, D).
        "valid_3axes_outputs": table(
            [(ALTITUDE, "altitude_m", [0.0]), (EXTERNAL, "tilt_deg", [0.0, 90.0]),
             (AIRSPEED, "airspeed_mps", [0.0, 10.0])],
            RIGID, [("collective", "rad")], [("load_factor", "1")], smooth),
        # Four one-point axes, no inputs: the smallest grid.
        "valid_4axes_single_point": table(
            [(ALTITUDE, "altitude_m", [500.0]), (EXTERNAL, "tilt_deg", [45.0]),
             (EXTERNAL, "flap_deg", [0.0]), (AIRSPEED, "airspeed_mps", [30.0])],
            RIGID, [], [], smooth),
    }
    base = seeds["valid_airspeed"]
    n_vals = 2
    data_offset = struct.unpack_from("<Q", base, 32)[0]
    seeds.update({
        "truncated": base[:-100],
        "trailing_bytes": reseal(base + b"\0" * 8),
        "bad_magic": reseal(patch(base, 0, b"TSSTITCX")),
        "bad_version": reseal(patch(base, 8, struct.pack("<I", 2))),
        "bad_checksum": patch(base, data_offset, struct.pack("<d", 0.5)),
        "nan_entry": reseal(patch(base, data_offset + 8 * 5, struct.pack("<d", math.nan))),
        "axis_not_increasing": reseal(patch(base, AXIS_VALUES_OFFSET + 8,
                                            struct.pack("<d", -1.0))),
        "name_not_utf8": reseal(patch(base, AXIS_VALUES_OFFSET + 8 * n_vals, b"\xff\xfe")),
        "unused_axis_count": reseal(patch(base, 136 + 4 * 3, struct.pack("<I", 1))),
        "zero_mass": reseal(patch(base, 56, struct.pack("<d", 0.0))),
        # Increasing, finite axis values whose spacing overflows (a reader that accepted
        # them located the top grid value at the bottom of its cell).
        "axis_spacing_overflow": table([(AIRSPEED, "airspeed_mps", [-1e308, 1e308])],
                                       RIGID, [], [], smooth),
    })
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "stitch_table")
    os.makedirs(out, exist_ok=True)
    for name, b in seeds.items():
        with open(os.path.join(out, name + ".tss"), "wb") as f:
            f.write(b)
        print(f"{name}.tss: {len(b)} bytes")


if __name__ == "__main__":
    main()
