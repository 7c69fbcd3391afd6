"""Benchmark (not a test): bbm's vectorised GGX eval against the same GGX in plain numpy.

    python python/bench/bench_eval.py [N]

Evaluates GGX(albedo = 1, roughness = 0.3, eta = 1.5) on N (default 10^6) random direction
pairs, best of 5 runs each, and prints both times and their ratio, on all threads and on one.
Compare ratios within one run only (the machine may be shared).
"""

import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
import bbm  # noqa: E402
from numpy_ggx import NumpyGGX  # noqa: E402


def best(f, repeat=5):
    t = []
    for _ in range(repeat):
        s = time.perf_counter()
        f()
        t.append(time.perf_counter() - s)
    return min(t)


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
    rng = np.random.default_rng(1)
    wi, wo = (rng.normal(size=(n, 3)) for _ in range(2))
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    wo /= np.linalg.norm(wo, axis=1, keepdims=True)
    wi[:, 2], wo[:, 2] = np.abs(wi[:, 2]), np.abs(wo[:, 2])
    b, m = bbm.parse("GGX(albedo = 1, roughness = 0.3, eta = 1.5)"), NumpyGGX()
    np.testing.assert_allclose(b.eval(wi[:1000], wo[:1000]), m.eval(wi[:1000], wo[:1000]),
                               rtol=1e-10, atol=1e-12)
    t_np = best(lambda: m.eval(wi, wo))
    print(f"numpy GGX eval, {n} pairs: {t_np * 1e3:8.1f} ms")
    for threads in (0, 1):
        bbm.set_num_threads(threads)
        t_b = best(lambda: b.eval(wi, wo))
        print(f"bbm   GGX eval, {n} pairs: {t_b * 1e3:8.1f} ms on {bbm.get_num_threads()} "
              f"thread(s): {t_np / t_b:.1f}x faster than numpy")
    bbm.set_num_threads(0)


if __name__ == "__main__":
    main()
