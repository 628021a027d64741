#!/usr/bin/env bash
# Installs the Debian packages quadflow builds with, and only those that are missing.
# Run as root it installs them with apt-get; run as another user it lists what is missing
# and stops, so that a developer machine is never changed behind its owner's back.
set -euo pipefail

packages=(
  build-essential cmake make
  libeigen3-dev libhdf5-dev libmetis-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libtomlplusplus-dev
)
# Extra groups, asked for by name: `install-deps.sh plots` adds the Python plotting stack.
for group in "$@"; do
  case "$group" in
    plots) packages+=(python3 python3-numpy python3-matplotlib python3-h5py) ;;
    *) echo "install-deps.sh: unknown group '$group' (allowed: plots)" >&2; exit 1 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

if [[ $(id -u) -ne 0 ]]; then
  echo "install-deps.sh: missing Debian packages: ${missing[*]} (run as root, or apt-get install them)" >&2
  exit 1
fi
echo "install-deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
