#!/usr/bin/env bash
# The Python package and the custom-model example (called by .ci/run).
# Creates a virtual environment, installs the package exactly as README.md says
# (`pip install ./python`), plus pytest, numpy, mitsuba and jax, and runs python/tests.
# Mitsuba's llvm_ad_rgb variant needs libLLVM >= 15: Debian's libllvm19 is installed with
# apt-get when apt is there (the tests that need it skip with a message otherwise).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)

# The custom-model example: the whole CLI with one more model, `check all` must pass on it.
cargo build --release --quiet -p bbm-custom-model
cargo test --release --quiet -p bbm-custom-model
custom=target/release/bbm-custom
"$custom" list | grep -q '^ *Minnaert'
"$custom" check all "Minnaert(albedo = 0.8, k = 2)" > /dev/null
out=$(mktemp -d)
"$custom" render-sphere --bsdf "Minnaert(k = 3)" -o "$out/sphere.png" --width 64 --height 64 -q
"$custom" plot --plot sample --bsdf "Minnaert(k = 3)" -o "$out/plot.pfm" --width 64 --height 32 -q
rm -r "$out"
echo "custom-model: Minnaert passes check all"

# Lint the binding and the example like the root crate.
if cargo clippy --version >/dev/null 2>&1; then
    cargo clippy -p bbm-python -p bbm-custom-model --all-targets --quiet -- -D warnings
fi

if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    if ! ls /usr/lib/*/libLLVM-19.so >/dev/null 2>&1; then
        (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libllvm19) \
            >/dev/null 2>&1 || echo "note: could not install libllvm19; Mitsuba's llvm tests will skip"
    fi
else
    echo "note: no apt-get (or not root): Mitsuba's llvm_ad_rgb tests will skip"
fi
llvm=$(ls /usr/lib/*/libLLVM-19.so /usr/lib/llvm-19/lib/libLLVM-19.so 2>/dev/null | head -n 1 || true)
if [ -n "$llvm" ]; then
    export DRJIT_LIBLLVM_PATH="$llvm"
fi

venv="${BBM_VENV:-$(mktemp -d)/venv}"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
# The README's install command:
"$venv/bin/pip" install --quiet ./python
# JAX for bbm.jax's tests (CPU wheels, ~100 MB; required in CI, so they cannot skip).
"$venv/bin/pip" install --quiet pytest numpy mitsuba jax
export BBM_REQUIRE_JAX=1

# The tests compare the package with the CLI; the example's binary is the full CLI.
export BBM_CLI="$PWD/$custom"
(cd python/tests && "$venv/bin/python" -m pytest -q -p no:cacheprovider .)
echo "python: $(( $(date +%s) - start )) s"
