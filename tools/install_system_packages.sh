#!/usr/bin/env bash
# Install the Debian packages of the named groups (tools/system-packages.txt) that are missing:
#   bash tools/install_system_packages.sh pipeline firmware [test cluster]
# As root: apt-get (update once, then install). Otherwise: print the one line to run and go on,
# so the Python parts still work; the sections that need a missing tool say what was not built.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
[ "$#" -gt 0 ] || { echo "usage: $0 GROUP... (groups: see $here/system-packages.txt)" >&2; exit 2; }
known="$(sed -e 's/#.*//' "$here/system-packages.txt" | awk 'NF >= 2 {print $2}' | sort -u)"
for group in "$@"; do
    grep -qx "$group" <<<"$known" || { echo "unknown package group '$group' (known: $(echo $known))" >&2; exit 2; }
done
mapfile -t wanted < <(sed -e 's/#.*//' "$here/system-packages.txt" \
    | awk -v groups="$*" 'BEGIN {n = split(groups, g, " "); for (i = 1; i <= n; i++) want[g[i]] = 1}
                          NF >= 2 && ($2 in want) {print $1}')
[ "${#wanted[@]}" -eq 0 ] && exit 0
missing=()
for pkg in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
[ "${#missing[@]}" -eq 0 ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
    echo "system packages missing (not a Debian system): ${missing[*]}" >&2
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "system packages missing; run: sudo apt-get install -y ${missing[*]}" >&2
    exit 0
fi
echo "installing system packages ($*): ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
