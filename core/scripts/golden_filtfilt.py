"""Golden data for core/src/signal.rs: scipy's Butterworth design and filtfilt.

Run: python3 core/scripts/golden_filtfilt.py > core/tests/data/filtfilt.json
(scipy >= 1.10). The Rust test compares to 1e-12.
"""
import json

import numpy as np
import scipy.signal as sig

rng = np.random.default_rng(3)
x = (0.2 + rng.standard_normal(400)).tolist()
fs = 1000.0
out = {"fs": fs, "x": x, "cases": []}
for kind, fc in [("lowpass", 6.0), ("highpass", 20.0), ("lowpass", 45.0)]:
    b, a = sig.butter(2, fc, kind, fs=fs)
    y = sig.filtfilt(b, a, np.array(x))
    out["cases"].append({"kind": kind, "fc": fc, "b": b.tolist(), "a": a.tolist(), "y": y.tolist()})
print(json.dumps(out))
