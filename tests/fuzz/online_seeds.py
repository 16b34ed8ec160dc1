#!/usr/bin/env python3
"""Writes the degenerate seeds of the fuzz_online corpus (corpus/online/).

Each seed is an input in the layout described at the top of fuzz_online.cc:
a settings byte, then 7 bytes per sample (op, dt code, two angle codes).
The geometry is the target's: r_a = 0.1 m, r_rl = (-0.6, 0) m, a = 0.8 m.

    python3 tests/fuzz/online_seeds.py   # rewrites the seed_*.bin files
"""
import math
import os
import struct

R_A, X_RL, Y_RL, A = 0.10, -0.60, 0.0, 0.80
HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "corpus", "online")

# settings bits
def WINDOW(w):
    assert 2 <= w <= 4
    return w - 2
SHORT_LINKS, TWO_ITERATIONS, REPORT_LEAVING, FIXED_PSD, NO_HUBER, SHORT_STUCK = (
    0x04, 0x08, 0x10, 0x20, 0x40, 0x80)
MAX_SAMPLES = 16
# op bits
NO_THETA1, NO_THETA2, ARM_OFFSET, SINGULAR, REPEAT, OUTLIER, RAW = 1, 2, 4, 8, 16, 32, 64
RESET = 0xFF


def code(theta):
    """The angle code of theta (rad), clamped to what a code can say."""
    return max(0, min(65535, round((theta - 0.2) / 2.8 * 65535)))


def dt_code(dt):
    """The dt code of a time step dt (s): (code - 2000) * 1e-5 s."""
    return max(0, min(65535, round(dt / 1e-5) + 2000))


def link_lengths(theta1, theta2):
    """l1, l2 from eq. 11, or None where it is singular."""
    s1, c1, s2, c2 = math.sin(theta1), math.cos(theta1), math.sin(theta2), math.cos(theta2)
    det = s1 * (-c2) - s2 * (-c1)
    if abs(det) < 1e-9:
        return None
    b1 = -(X_RL - R_A * (c1 - c2))
    b2 = -(Y_RL - R_A * (s1 - s2))
    return ((-c2) * b1 - s2 * b2) / det, (s1 * b2 - (-c1) * b1) / det


def find(predicate):
    """Angle codes (theta1 first) whose configuration satisfies predicate(l1, l2)."""
    best = None
    for i in range(0, 65536, 97):
        for j in range(0, 65536, 97):
            theta1, theta2 = 0.2 + 2.8 * i / 65535, 0.2 + 2.8 * j / 65535
            l = link_lengths(theta1, theta2)
            if l is None:
                continue
            score = predicate(*l)
            if score is not None and (best is None or score < best[0]):
                best = (score, i, j)
    return best[1], best[2]


def sample(op, dt, c1, c2, raw=()):
    data = struct.pack("<BHHH", op, dt_code(dt), c1, c2)
    for value in raw:
        data += struct.pack("<d", value)
    return data


def seed(name, settings, samples):
    assert len(samples) <= MAX_SAMPLES, (name, len(samples))
    with open(os.path.join(OUT, "seed_" + name + ".bin"), "wb") as f:
        f.write(bytes([settings]) + b"".join(samples))


def main():
    c1, c2 = code(2.356), code(0.785)  # the substitute geometry's start
    rocking = [(code(2.356 + 0.05 * math.sin(0.5 * k)), code(0.785 + 0.05 * math.cos(0.4 * k)))
               for k in range(MAX_SAMPLES)]
    # The singular configuration: theta2 = theta1 (parallel links), exactly
    # and nearly, entered from a regular start.
    seed("singular", WINDOW(4), [sample(0, 0.01, c1, c2)] * 2 +
         [sample(SINGULAR, 0.01, code(1.6), k) for k in range(8)] +
         [sample(0, 0.01, code(1.6), code(1.6))] * 3 + [sample(0, 0.01, c1, c2)] * 3)
    # A contact at a link end: l1 = 0 (the joint at the contact), then l2 at
    # a2; and the same angles with links of 0.4 m, past their ends.
    at_zero = find(lambda l1, l2: abs(l1) if 0.05 < l2 < 0.75 else None)
    at_end = find(lambda l1, l2: abs(l2 - A) if 0.05 < l1 < 0.75 else None)
    ends = ([sample(0, 0.01, c1, c2)] * 2 + [sample(0, 0.01, *at_zero)] * 6 +
            [sample(0, 0.01, *at_end)] * 6 + [sample(0, 0.01, c1, c2)] * 2)
    seed("link_end", WINDOW(3) | TWO_ITERATIONS, ends)
    seed("past_link_end", WINDOW(2) | SHORT_LINKS, ends)
    # A sensor that never reads, then the other one too.
    seed("theta2_never_reads", WINDOW(4),
         [sample(NO_THETA2, 0.01, *rocking[k]) for k in range(12)] +
         [sample(NO_THETA1 | NO_THETA2, 0.01, c1, c2)] * 4)
    seed("theta1_never_reads", WINDOW(2) | REPORT_LEAVING,
         [sample(NO_THETA1, 0.01, *rocking[k]) for k in range(16)])
    # Gaps in time: 0.6 s, twice, with both sensors silent across one.
    seed("time_gaps", WINDOW(4) | REPORT_LEAVING,
         [sample(0, 0.01, *rocking[k]) for k in range(5)] + [sample(0, 0.6, *rocking[5])] +
         [sample(0, 0.01, *rocking[k]) for k in range(6, 10)] +
         [sample(NO_THETA1 | NO_THETA2, 0.6, c1, c2), sample(0, 0.6, *rocking[10])] +
         [sample(0, 0.01, *rocking[k]) for k in range(11, 15)])
    # A burst of outliers (robust loss on, then off).
    for settings, name in ((WINDOW(4), "outlier_burst"), (WINDOW(4) | NO_HUBER, "outlier_burst_no_huber")):
        seed(name, settings,
             [sample(0, 0.01, *rocking[k]) for k in range(5)] +
             [sample(OUTLIER, 0.01, rocking[k][0], 40000 + 997 * k) for k in range(5, 10)] +
             [sample(0, 0.01, *rocking[k]) for k in range(10, 16)])
    # Repeated and backward times among good samples (each is rejected).
    seed("repeated_times", WINDOW(3),
         [sample(0, 0.01, *rocking[k]) for k in range(4)] + [sample(0, 0.0, *rocking[4])] * 3 +
         [sample(0, -0.005, *rocking[5]), sample(0, 0.01, *rocking[6])] +
         [sample(0, 0.0, *rocking[6])] * 2 + [sample(0, 0.01, *rocking[k]) for k in range(7, 11)])
    # A stuck sensor (exactly repeated readings) past a short stuck_seconds.
    seed("stuck_sensor", WINDOW(4) | SHORT_STUCK | FIXED_PSD,
         [sample(0, 0.01, *rocking[0])] + [sample(REPEAT, 0.01, c1, c2)] * 11 +
         [sample(0, 0.01, *rocking[k]) for k in range(1, 5)])
    # Moving arms, a reset midway, raw non-finite and huge readings.
    seed("arms_reset_raw", WINDOW(2) | TWO_ITERATIONS | REPORT_LEAVING,
         [sample(ARM_OFFSET, 0.01, *rocking[k]) for k in range(5)] + [sample(RESET, 0, 0, 0)] +
         [sample(RAW, 0.01, 0, 0, (math.inf, 0.785)), sample(RAW, 0.01, 0, 0, (math.nan, math.nan)),
          sample(RAW, 0.01, 0, 0, (1e308, -1e308)), sample(RAW, 0.01, 0, 0, (5e-324, 0.785)),
          sample(RAW, 0.01, 0, 0, (2.356, 0.785))] +
         [sample(0, 0.01, *rocking[k]) for k in range(5, 10)])


if __name__ == "__main__":
    main()
