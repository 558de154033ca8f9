#!/usr/bin/env python3
"""Golden DTW distances and paths from dtaidistance (C implementation).

Writes tests/data/golden_dtaidistance.json, read by tests/golden.rs.
Reproduce:  pip install dtaidistance==2.5.1 numpy
            python3 segmenters/dtw/scripts/golden_dtaidistance.py

Conventions of dtaidistance (checked by the Rust test):
- distance_fast / warping_path_fast: local cost (x-y)^2, returns sqrt(sum);
- inner_dist="euclidean": local cost |x-y| (||x-y||_2 in n-D), raw sum;
- window=w means |i-j| < w, widened by the length difference; our band
  radius r corresponds to window = r + 1.
Each case stores `band` as our radius r (null: no band).
"""
import json
import os
import sys

import numpy as np
import dtaidistance
from dtaidistance import dtw, dtw_ndim

rng = np.random.default_rng(20240611)
cases = []


def kw(r):
    return {} if r is None else {"window": r + 1}


# 1-D, squared cost: distance and path (>= 20 pairs, varied lengths, with/without band)
for k in range(30):
    n = int(rng.integers(2, 160))
    m = int(rng.integers(2, 160)) if k % 3 else n
    x = np.cumsum(rng.normal(size=n))
    y = np.cumsum(rng.normal(size=m))
    r = None if k % 2 == 0 else int(rng.integers(0, 12))
    d = dtw.distance_fast(x, y, use_pruning=False, **kw(r))
    path, dp = dtw.warping_path_fast(x, y, include_distance=True, **kw(r))
    assert abs(d - dp) <= 1e-9 * max(1.0, d)
    cases.append(dict(kind="path", cost="squared", root=True, dims=1, band=r,
                      x=x.tolist(), y=y.tolist(), distance=d,
                      path=[[int(i), int(j)] for i, j in path]))

# 1-D, absolute cost (inner_dist="euclidean"): distance only (raw sum)
for k in range(10):
    n = int(rng.integers(2, 120))
    m = int(rng.integers(2, 120))
    x = rng.normal(size=n)
    y = rng.normal(size=m)
    r = None if k % 2 == 0 else int(rng.integers(0, 10))
    d = dtw.distance_fast(x, y, use_pruning=False, inner_dist="euclidean", **kw(r))
    cases.append(dict(kind="distance", cost="absolute", root=False, dims=1, band=r,
                      x=x.tolist(), y=y.tolist(), distance=d))

# n-D (3 channels): squared (sqrt of sum) and euclidean (raw sum), distance and path
for k in range(10):
    n = int(rng.integers(2, 80))
    m = int(rng.integers(2, 80))
    x = rng.normal(size=(n, 3))
    y = rng.normal(size=(m, 3))
    r = None if k % 2 == 0 else int(rng.integers(0, 8))
    d = dtw_ndim.distance_fast(x, y, use_pruning=False, **kw(r))
    path, dp = dtw_ndim.warping_path(x, y, include_distance=True, **kw(r))
    assert abs(d - dp) <= 1e-9 * max(1.0, d)
    cases.append(dict(kind="path", cost="squared", root=True, dims=3, band=r,
                      x=x.ravel().tolist(), y=y.ravel().tolist(), distance=d,
                      path=[[int(i), int(j)] for i, j in path]))
    de = dtw_ndim.distance(x, y, use_pruning=False, inner_dist="euclidean", **kw(r))
    cases.append(dict(kind="distance", cost="absolute", root=False, dims=3, band=r,
                      x=x.ravel().tolist(), y=y.ravel().tolist(), distance=de))

out = dict(peer="dtaidistance " + dtaidistance.__version__,
           generated_by="segmenters/dtw/scripts/golden_dtaidistance.py",
           cases=cases)
here = os.path.dirname(os.path.abspath(__file__))
path = os.path.join(here, "..", "tests", "data", "golden_dtaidistance.json")
with open(path, "w") as f:
    json.dump(out, f, separators=(",", ":"))
print(f"wrote {len(cases)} cases to {os.path.normpath(path)}", file=sys.stderr)
