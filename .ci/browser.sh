#!/usr/bin/env bash
# Installs what the report's browser test needs (tests/report.rs opens the report in headless
# Chromium): Debian's chromium. Skips with a message where apt is not available; the test
# itself then fails under CI=true, so a missing browser is never a silent pass.
set -euo pipefail
if command -v chromium >/dev/null 2>&1; then
    echo "browser: $(chromium --version 2>/dev/null || echo chromium)"
    exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
    echo "browser: apt-get is not available here; skipping the chromium install" >&2
    exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq chromium >/dev/null
echo "browser: $(chromium --version 2>/dev/null || echo chromium installed)"
