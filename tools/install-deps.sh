#!/usr/bin/env bash
# Installs magcal's build and test dependencies from Debian 12's packages (run as root).
set -euo pipefail
PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libceres-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-sgp4            # ships the SGP4 verification set (SGP4-VER.TLE, tcppver.out)
  libcairo2-dev fonts-dejavu-core   # report figures (Cairo; DejaVu Sans for their text)
  libfast-float-dev       # correctly rounded, fast number parsing of CSV cells
  pybind11-dev python3-dev python3-numpy   # the Python module (python/)
  python3-pytest python3-pandas python3-dask python3-distributed   # its tests and magcal.dask
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
