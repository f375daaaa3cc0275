#!/bin/sh
# Run the headless workbench tests against FreeCAD 1.0, in a Debian 13 (trixie) root built with debootstrap.
#
#   sudo tests/workbench/trixie_freecad1.sh [ROOT]      (default ROOT: /var/tmp/arbench-trixie)
#
# Debian 12 packages FreeCAD 0.20.2 only; trixie packages 1.0. The root is built once (network-bound, from
# the Debian mirror, about 1.5 GB with FreeCAD's Qt) and reused. The checkout is bind-mounted read-only at
# /arbench and the tests run with trixie's own Python, FreeCAD and packages (no project venv). It prints
# pytest's summary and exits with pytest's status. Not part of .ci/run: it needs root and the network.
set -eu

ROOT=${1:-/var/tmp/arbench-trixie}
MIRROR=${ARBENCH_DEBIAN_MIRROR:-http://deb.debian.org/debian}
REPO=$(cd "$(dirname "$0")/../.." && pwd)
PACKAGES="freecad python3-pytest python3-numpy python3-pydantic python3-jsonschema python3-trimesh python3-httpx python3-networkx"  # python3-fcl is not in trixie: the fcl tests fail there

if [ "$(id -u)" -ne 0 ]; then
    echo "trixie_freecad1.sh: run as root (debootstrap and chroot need it)" >&2
    exit 2
fi
command -v debootstrap >/dev/null || { apt-get update -q && apt-get install -y -q debootstrap; }

if [ ! -x "$ROOT/bin/sh" ]; then
    debootstrap --variant=minbase trixie "$ROOT" "$MIRROR"
fi
chroot "$ROOT" sh -c "apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $PACKAGES"

mkdir -p "$ROOT/arbench" "$ROOT/proc"
mountpoint -q "$ROOT/arbench" || mount --bind -o ro "$REPO" "$ROOT/arbench"
mountpoint -q "$ROOT/proc" || mount -t proc proc "$ROOT/proc"
cleanup() { umount "$ROOT/arbench" 2>/dev/null || true; umount "$ROOT/proc" 2>/dev/null || true; }
trap cleanup EXIT

chroot "$ROOT" freecadcmd --version 2>&1 | head -1 || true
chroot "$ROOT" env HOME=/tmp PYTHONPATH=/arbench PYTHONDONTWRITEBYTECODE=1 ARBENCH_FREECADCMD=/usr/bin/freecadcmd \
    sh -c "cd /arbench && python3 -m pytest -p no:cacheprovider -q -o addopts='' tests/workbench > /tmp/pytest.log 2>&1;
           status=\$?; tail -40 /tmp/pytest.log; exit \$status"
