"""Speed of the PyPI `adaptive-oscillator` package (0.2.1) on the data the
criterion bench `benches/afo.rs` uses: y(t) = sqrt(2) sin(2 pi 0.8 t) sampled
at 1 kHz (dt = 1 ms), fed sample by sample.

    pip install adaptive-oscillator==0.2.1
    python3 segmenters/afo/scripts/peer_speed.py [n_samples]

Prints the time per sample and samples per second. The peer integrates each
update with scipy's solve_ivp (RK45, max_step 0.01) holding the input
constant (its own method); its defaults (eta=1, nu=10, 3 harmonics) are kept,
with omega_init set to the true frequency so that it works on the signal.
"""

import sys
import time

import numpy as np
from adaptive_oscillator.definitions import AOParameters
from adaptive_oscillator.oscillator import AdaptiveOscillator

try:  # the package logs every update at debug level through loguru
    from loguru import logger

    logger.remove()
except Exception:  # pragma: no cover
    pass


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
    dt = 1e-3
    f = 0.8
    t = np.arange(1, n + 1) * dt
    y = np.sqrt(2.0) * np.sin(2 * np.pi * f * t)
    ao = AdaptiveOscillator(AOParameters(omega_init=2 * np.pi * f))
    # warm-up (imports, first call)
    AdaptiveOscillator(AOParameters(omega_init=2 * np.pi * f)).update(dt, 0.0)
    t0 = time.perf_counter()
    for ti, yi in zip(t, y):
        ao.update(float(ti), float(yi))
    el = time.perf_counter() - t0
    print(f"adaptive-oscillator 0.2.1: {n} samples in {el:.3f} s: "
          f"{el / n * 1e6:.1f} us/sample, {n / el:,.0f} samples/s; "
          f"final omega/2pi = {ao.omega / 2 / np.pi:.4f} Hz (true {f})")


if __name__ == "__main__":
    main()
