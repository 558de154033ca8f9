#!/usr/bin/env python3
"""Peer of `taskframe-side-by-side afo`: the PyPI `adaptive-oscillator`
0.2.1 on the same signal, √2 sin(2π·0.8 t) at 1 kHz, fed sample by sample
(its defaults: 3 harmonics, scipy solve_ivp per update; see
segmenters/afo/scripts/peer_speed.py). Prints ns per sample over 2000
samples.

    pip install adaptive-oscillator==0.2.1
    python3 benches/peers/afo.py
"""
import time

import numpy as np
from adaptive_oscillator.definitions import AOParameters
from adaptive_oscillator.oscillator import AdaptiveOscillator

try:  # the package logs every update at debug level through loguru
    from loguru import logger

    logger.remove()
except Exception:  # pragma: no cover
    pass

n, dt, f = 2000, 1e-3, 0.8
t = np.arange(1, n + 1) * dt
y = np.sqrt(2.0) * np.sin(2 * np.pi * f * t)
AdaptiveOscillator(AOParameters(omega_init=2 * np.pi * f)).update(dt, 0.0)
ao = AdaptiveOscillator(AOParameters(omega_init=2 * np.pi * f))
t0 = time.perf_counter()
for ti, yi in zip(t, y):
    ao.update(float(ti), float(yi))
print("%.1f" % ((time.perf_counter() - t0) / n * 1e9))
