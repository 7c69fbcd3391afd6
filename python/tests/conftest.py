import os
import shutil
import subprocess

import numpy as np
import pytest


def random_directions(n, rng, upper=True):
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    if upper:
        v[:, 2] = np.abs(v[:, 2])
    return v


class ConstantBsdf:
    """A Python-defined BSDF (0.1 everywhere): it has no derivatives."""

    def eval(self, wi, wo, component="all", unit="radiance"):
        return np.full((len(wi), 3), 0.1)

    def pdf(self, wi, wo, component="all", unit="radiance"):
        return np.full(len(wi), 0.1)

    def sample(self, wo, u, component="all", unit="radiance"):
        return wo, np.full(len(wo), 0.1)


def mitsuba_llvm_or_skip():
    """Set Mitsuba's llvm_ad_rgb variant, or skip the test (libLLVM missing or too old)."""
    import mitsuba as mi
    try:
        mi.set_variant("llvm_ad_rgb")
    except Exception as e:
        pytest.skip(f"llvm_ad_rgb unavailable ({e}); install libllvm19 and set "
                    "DRJIT_LIBLLVM_PATH to its libLLVM-19.so")


@pytest.fixture
def rng():
    return np.random.default_rng(7)


@pytest.fixture(scope="session")
def cli():
    """The bbm command line (BBM_CLI, else `bbm` on PATH), to compare the package with."""
    exe = os.environ.get("BBM_CLI") or shutil.which("bbm")
    if not exe:
        pytest.skip("no bbm binary: set BBM_CLI (.ci/python.sh does)")

    def run(*args, stdin=None, check=True):
        return subprocess.run([exe, *args], input=stdin, capture_output=True, text=True,
                              check=check)

    return run
