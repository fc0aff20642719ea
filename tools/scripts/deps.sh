#!/usr/bin/env bash
# Installs the Debian 12 packages listed in cmake/debian-packages.txt that are missing, or
# those of another list given as the argument (e.g. tests/bench/bench-packages.txt; one
# package a line, '#' starts a comment). Run as root (or with sudo available). Does nothing
# when everything is installed.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
list=${1:-$here/cmake/debian-packages.txt}
mapfile -t pkgs < <(sed -e 's/#.*//' -e 's/[[:space:]]*$//' -e 's/^[[:space:]]*//' "$list" | grep -v '^$')
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "installing: ${missing[*]}" >&2
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "deps.sh: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  sudo=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
