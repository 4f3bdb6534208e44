#!/usr/bin/env bash
# Installs, with apt-get, exactly the Debian 12 packages smlc needs that are missing.
# Idempotent: a second run installs nothing. Must run as root (or with sudo available).
set -euo pipefail

packages=(
  # build
  cmake g++ make pkg-config clang-format ccache
  # libraries the code links or includes
  libeigen3-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libmatio-dev libspectra-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # fuzzers (libFuzzer) and the sanitizer runtime
  clang-14 libclang-rt-14-dev
  # oracles and plots
  python3 python3-numpy python3-scipy python3-matplotlib octave octave-control
  # the Python package (issue 16): pybind11, the headers, pytest, and the venv install
  pybind11-dev python3-dev python3-pytest python3-setuptools python3-wheel python3-venv
  # running file-permission tests as an unprivileged user
  util-linux
  # sweeps across machines (issue 15): Open MPI's mpirun and the headers
  openmpi-bin libopenmpi-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} Debian packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
