"""Benchmark (not a test): `bbm.check(numpy_ggx, "sample")` with default options.

    python python/bench/bench_check.py [TEST ...]

Times each check (default: sample) on the numpy GGX of the test suite and on bbm's own GGX,
and counts the calls bbm makes into the Python model (the price of Python is per call).
"""

import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
import bbm  # noqa: E402
from numpy_ggx import NumpyGGX  # noqa: E402


def main():
    tests = sys.argv[1:] or ["sample"]
    for test in tests:
        m = NumpyGGX()
        s = time.perf_counter()
        r = bbm.check(m, test)
        t_py = time.perf_counter() - s
        s = time.perf_counter()
        bbm.check(bbm.parse("GGX(albedo = 1, roughness = 0.3, eta = 1.5)"), test)
        t_rs = time.perf_counter() - s
        calls = sum(m.calls.values())
        print(f"{test}: numpy GGX {t_py:.1f} s ({'PASS' if r.passed else 'FAIL'}), "
              f"{calls} Python calls {dict(m.calls)}; bbm GGX {t_rs:.2f} s")


if __name__ == "__main__":
    main()
