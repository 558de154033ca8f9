#!/usr/bin/env python3
"""Peer of `taskframe analyze` on the 10-minute set (2 trials x 5 min,
motion and force at 100 Hz, 8 EMG channels at 1 kHz, 55 MB of CSV, written
by `cargo run --release -p taskframe-data-recorded --example load_time --
0 DIR`): the same stages written in numpy/scipy as a researcher would:
read the CSV files (pandas.read_csv, C parser;
numpy.loadtxt is 2-3x slower), EMG per docs/method.md section 4
(20 Hz high-pass, full-wave rectify, 6 Hz low-pass, 2nd-order Butterworth
forward and backward, divide by MVC), cut the trial.toml segments, resample
every segment of every stream onto 100 phase points (numpy.interp), mean
and standard deviation per phase, derivatives of the mean motion
(numpy.gradient) and the normalised comparisons of eqs. (8)-(10) and the
stiffness ratio of eq. (11). It writes no report. Prints the wall time in
seconds from the first file read to the last number (imports excluded).

    pip install numpy scipy pandas
    python3 benches/peers/analyze_numpy.py DIR
"""
import os
import sys
import time
import tomllib

import numpy as np
import pandas as pd
from scipy.signal import butter, filtfilt

PHASES = 100


def load(path):
    df = pd.read_csv(path)
    return df.to_numpy(dtype=np.float64), list(df.columns[1:])


def phase_resample(t, v, bounds):
    phi = np.linspace(0.0, 1.0, PHASES)
    out = np.empty((len(bounds), PHASES, v.shape[1]))
    vt = np.ascontiguousarray(v.T)
    for k, (a, b) in enumerate(bounds):
        tq = a + phi * (b - a)
        i0 = max(np.searchsorted(t, a) - 1, 0)
        i1 = np.searchsorted(t, b) + 1
        for c in range(v.shape[1]):
            out[k, :, c] = np.interp(tq, t[i0:i1], vt[c, i0:i1])
    return out


def norm(v):
    r = (v.max() - v.min()) / 2.0
    return (v - v.mean()) / r if r > 0 else np.zeros_like(v)


def main():
    root = sys.argv[1]
    t0 = time.perf_counter()
    results = []
    for trial in ("trial0", "trial1"):
        d = os.path.join(root, trial)
        with open(os.path.join(d, "trial.toml"), "rb") as f:
            meta = tomllib.load(f)
        bounds = meta["segments"]["bounds"]
        mvc = meta["emg"]["mvc"]
        motion, _ = load(os.path.join(d, "motion.csv"))
        force, _ = load(os.path.join(d, "force.csv"))
        emg, names = load(os.path.join(d, "emg.csv"))
        fs = 1.0 / np.median(np.diff(emg[:, 0]))
        bh, ah = butter(2, 20.0, btype="high", fs=fs)
        bl, al = butter(2, 6.0, btype="low", fs=fs)
        act = np.empty((emg.shape[0], len(names)))
        for c, name in enumerate(names):
            x = filtfilt(bh, ah, emg[:, c + 1])
            act[:, c] = filtfilt(bl, al, np.abs(x)) / mvc[name]
        pm = phase_resample(motion[:, 0], motion[:, 1:], bounds)
        pf = phase_resample(force[:, 0], force[:, 1:], bounds)
        pa = phase_resample(emg[:, 0], act, bounds)
        results.append((pm, pf, pa, np.mean([b - a for a, b in bounds])))
    pm = np.concatenate([r[0] for r in results])
    pf = np.concatenate([r[1] for r in results])
    mu_x, sd_x = pm.mean(axis=0), pm.std(axis=0, ddof=1)
    mu_f, sd_f = pf.mean(axis=0), pf.std(axis=0, ddof=1)
    duration = np.mean([r[3] for r in results])
    dphi = duration / (PHASES - 1)
    out = []
    for c in range(3):
        x = mu_x[:, c]
        v = np.gradient(x, dphi)
        a = np.gradient(v, dphi)
        fn = norm(mu_f[:, c])
        out += [np.mean(np.abs(fn - norm(x))), np.mean(np.abs(fn - norm(v))),
                np.mean(np.abs(fn - norm(a))), sd_x[:, c].mean(), sd_f[:, c].mean()]
        first = abs(results[0][1].mean(axis=0)[:, c].mean()) / results[0][2].mean()
        last = abs(results[-1][1].mean(axis=0)[:, c].mean()) / results[-1][2].mean()
        out.append(first / last)
    el = time.perf_counter() - t0
    assert np.all(np.isfinite(out))
    print("%.4f" % el)


if __name__ == "__main__":
    main()
