#!/usr/bin/env bash
# Installs every Debian 12 package ecotraj needs to build and test. Idempotent: packages already
# present are skipped, so a second run does nothing. Must run as root (or with sudo available).
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libceres-dev libsuitesparse-dev
  liborocos-kdl-dev liburdfdom-dev liburdfdom-headers-dev
  libsundials-dev
  nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox
  pybind11-dev python3-dev python3-numpy python3-pytest  # the Python module (python/)
  python3-matplotlib  # examples/plan_ur5e.py
  clang libclang-rt-14-dev  # the sanitizer and fuzzing build (.ci/run's build-asan)
  libopenmpi-dev openmpi-bin  # dataset generation on MPI ranks (optional at build time)
  coinor-libipopt-dev  # the IPOPT peer of the oracle, with MUMPS (optional at build time)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: missing packages (${missing[*]}) and not root; run as root" >&2
    exit 1
  fi
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
