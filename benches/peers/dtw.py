#!/usr/bin/env python3
"""Peer of `taskframe-side-by-side dtw-distance|dtw-path`: dtaidistance (C)
on the same two 1000-sample random walks (xorshift64, as `walk()` in
segmenters/dtw/benches/dtw.rs), squared cost, root, no band, no pruning.
Prints the median of 50 calls in ms.

    pip install dtaidistance==2.5.1 numpy
    python3 benches/peers/dtw.py distance|path
"""
import statistics
import sys
import time

import numpy as np
from dtaidistance import dtw

M64 = (1 << 64) - 1


def walk(n, s):
    out = np.empty(n)
    v = 0.0
    for k in range(n):
        s ^= (s << 13) & M64
        s ^= s >> 7
        s ^= (s << 17) & M64
        v += (s >> 11) / float(1 << 53) - 0.5
        out[k] = v
    return out


def median_ms(f, reps):
    for _ in range(reps // 10 + 1):
        f()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1e3


x, y = walk(1000, 1), walk(1000, 2)
if sys.argv[1:] == ["distance"]:
    print("%.4f" % median_ms(lambda: dtw.distance_fast(x, y, use_pruning=False), 50))
elif sys.argv[1:] == ["path"]:
    print("%.4f" % median_ms(lambda: dtw.warping_path_fast(x, y, include_distance=True), 50))
else:
    sys.exit("usage: dtw.py distance|path")
