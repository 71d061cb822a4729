#!/usr/bin/env bash
# Idempotent set-up: Debian libraries (where root and missing), then .venv with the package.
set -euo pipefail
cd "$(dirname "$0")/.."

# chromium: the headless browser the report.html test (tests/populate/test_report_html.py) drives.
debs="libusb-1.0-0 libegl1 libgl1 libgl1-mesa-dri libgomp1 chromium"
missing=""
for p in $debs; do
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done
if [ -n "$missing" ]; then
  if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
    echo "setup: installing Debian packages:$missing"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q $missing >/dev/null \
      || { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $missing >/dev/null; }
  else
    echo "setup: missing Debian packages:$missing (install them as root: apt-get install$missing)" >&2
  fi
fi

if [ ! -x .venv/bin/python ]; then
  python3.11 -m venv .venv 2>/dev/null || python3 -m venv .venv
fi
# torch first and pinned: 2.13.0 is the CPU build on this machine's disk; any other spec
# pulls a multi-GB CUDA build.
.venv/bin/pip install -q torch==2.13.0
.venv/bin/pip install -q -e '.[test]'
