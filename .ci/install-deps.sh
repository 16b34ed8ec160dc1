#!/usr/bin/env bash
# Installs what cradle needs to build, test and plot, from Debian packages
# only, skipping what is already installed. Run as root (or with sudo).
# With arguments, installs those packages instead (the CI jobs' extras).
set -euo pipefail
packages=("$@")
((${#packages[@]} > 0)) || packages=(
  build-essential cmake          # compiler and build system
  libceres-dev                   # Ceres Solver 2.1: least squares, autodiff
  libeigen3-dev                  # Eigen 3.4: small dense linear algebra
  libgoogle-glog-dev             # glog: Ceres' logging
  libcli11-dev                   # CLI11: the command line
  libyaml-cpp-dev                # yaml-cpp: model and scenario files
  libgtest-dev libgmock-dev      # GoogleTest: unit tests
  libbenchmark-dev               # Google Benchmark: speed benchmarks
  gnuplot-nox fonts-dejavu-core  # gnuplot and the font of the figures
  pybind11-dev python3-dev       # the Python module
  python3-numpy                  # its arrays, and its tests
  python3-setuptools python3-wheel python3-venv python3-pip  # pip install . (its test)
  python3-distributed            # optional: estimate_files on a Dask cluster (its test)
)
missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
if ((${#missing[@]} > 0)); then
  sudo=""
  if [[ $(id -u) -ne 0 ]]; then sudo="sudo"; fi
  echo "installing: ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
