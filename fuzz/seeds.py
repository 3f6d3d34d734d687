#!/usr/bin/env python3
"""Seed inputs for the `controller` fuzz target (format: fuzz_targets/controller.rs):
plausible frame sequences the fuzzer mutates from, so that it starts inside the
monitors' windows rather than at the input checks. Deterministic (seeded).

Usage: python3 fuzz/seeds.py DIR   (writes seed-*.bin into DIR)
"""
import os
import random
import sys

FIELDS = 1 + 4 + 3 + 3 + 8 + 8 + 4 + 4
LENGTH0, FORCE0 = 1 + 4 + 3 + 3, 1 + 4 + 3 + 3 + 8


def plausible(rng, scale=8):
    """Tag 0 (typical + spread * i8 / 127) with a small noise payload."""
    return bytes([0, rng.randint(-scale, scale) & 0xFF])


def frame(rng, tick_op=0, repeats=0, star=False, fields=None):
    flags = 0b1110 | (1 if star else 0)  # gyros and struts fresh, the configured strut count
    # The tick op's payload: back 3, forward 1 + 40, or tick 2^40.
    payload = {5: bytes([3]), 6: (40).to_bytes(2, "little"), 7: (1 << 40).to_bytes(8, "little")}.get(tick_op, b"")
    out = bytearray([(repeats << 3) | tick_op]) + payload + bytes([flags])
    for i in range(FIELDS):
        out += fields(i) if fields else plausible(rng)
    return bytes(out)


def stream(rng, n, failed=None, onset=None, kind=None):
    out = bytearray()
    for k in range(n):
        def fields(i, k=k):
            if failed is not None and k >= onset:
                if kind == "fractured" and i == FORCE0 + failed:
                    return bytes([0, 0x81])  # load cell at -1 N: the spring no longer bears
                if kind == "stuck" and i == LENGTH0 + failed:
                    return bytes([7])  # the encoder holds its last value
            return plausible(rng)
        out += frame(rng, star=(k % 10 == 0), fields=fields)
    return bytes(out)


def main():
    d = sys.argv[1]
    os.makedirs(d, exist_ok=True)
    rng = random.Random(20261223)
    seeds = {
        "nominal": stream(rng, 50),
        "fractured-strut-1": stream(rng, 50, failed=0, onset=20, kind="fractured"),
        "stuck-strut-2": stream(rng, 50, failed=1, onset=20, kind="stuck"),
        # Long quiet stretches: each frame stepped 32 times.
        "held": b"".join(frame(rng, repeats=31, star=(k % 3 == 0)) for k in range(20)),
        # Time games: repeated, backwards, a gap, an arbitrary tick.
        "ticks": b"".join(frame(rng, tick_op=op) for op in (0, 4, 5, 0, 6, 0, 7, 0)),
    }
    for name, data in seeds.items():
        with open(os.path.join(d, f"seed-{name}.bin"), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
