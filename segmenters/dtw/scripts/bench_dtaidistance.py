#!/usr/bin/env python3
"""dtaidistance (C) on the same data as benches/dtw.rs, for docs/perf/dtw.md.

pip install dtaidistance==2.5.1 numpy
python3 segmenters/dtw/scripts/bench_dtaidistance.py

Random walks from the same xorshift64 generator as `walk()` in the bench.
Times are the median of repeated runs (seconds -> ms).
Our band radius r is dtaidistance's window = r + 1.
"""
import statistics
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


def med(f, reps):
    f()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1e3


x, y = walk(1000, 1), walk(1000, 2)
print("dtaidistance distance_fast 1000x1000 (use_pruning=False): %.3f ms"
      % med(lambda: dtw.distance_fast(x, y, use_pruning=False), 50))
print("  value: %.12f" % dtw.distance_fast(x, y, use_pruning=False))
print("dtaidistance warping_path_fast 1000x1000: %.3f ms"
      % med(lambda: dtw.warping_path_fast(x, y, include_distance=True), 20))
for r in [10, 50, 100, 200, 500]:
    a = med(lambda: dtw.distance_fast(x, y, window=r + 1, use_pruning=False), 50)
    b = med(lambda: dtw.warping_path_fast(x, y, include_distance=True, window=r + 1), 20)
    print("band r=%d: distance_fast %.3f ms, warping_path_fast %.3f ms" % (r, a, b))
xl, yl = walk(10000, 3), walk(10000, 4)
for r in [10, 100]:
    print("n=10000 band r=%d: distance_fast %.3f ms"
          % (r, med(lambda: dtw.distance_fast(xl, yl, window=r + 1, use_pruning=False), 10)))
