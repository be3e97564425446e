#!/usr/bin/env bash
# Installs the Debian packages mimukit builds against. Does nothing when all are present.
# Runs `apt-get update` once, only when something is missing.
set -euo pipefail
# gnuplot-nox: the plots of the HTML reports (eval/report.h). pybind11-dev, python3-dev,
# python3-numpy, python3-pytest: the Python module mimukit (python/) and its tests; without them
# the build skips the module with a message.
PKGS=(cmake g++ make pkg-config ccache
      libceres-dev libeigen3-dev libsuitesparse-dev libgoogle-glog-dev
      libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev libmatio-dev zlib1g-dev
      gnuplot-nox pybind11-dev python3-dev python3-numpy python3-pytest
      parallel  # GNU parallel: the batch test runs a job list through it
      clang libclang-rt-14-dev)  # clang + its sanitizer/libFuzzer runtimes: scripts/ci_fuzz.sh
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "install_deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
