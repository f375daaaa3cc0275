#!/usr/bin/env bash
# arbench quick start: `./run.sh demo` runs the main job, `./run.sh test` runs the whole test suite.
# Each installs what it needs first: Debian packages (when root), a virtual environment, the project.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
venv="$here/.venv"
apt_packages=(freecad-python3 chromium xvfb postgresql fonts-dejavu-core)

log() { printf '\033[1m[run.sh]\033[0m %s\n' "$*" >&2; }

missing_apt_packages() {
    local pkg
    for pkg in "${apt_packages[@]}"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || printf '%s\n' "$pkg"
    done
    # what building the venv needs, checked on the tools themselves (python3 may not be Debian's):
    # a C compiler and Python's headers for the contact kernel, and venv with pip
    command -v cc >/dev/null || printf '%s\n' gcc libc6-dev
    python3 -c 'import os, sysconfig; raise SystemExit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' \
        2>/dev/null || printf '%s\n' python3-dev
    [ -x "$venv/bin/python" ] || python3 -c 'import ensurepip, venv' 2>/dev/null || printf '%s\n' python3-venv
}

ensure_system_packages() {
    command -v dpkg-query >/dev/null || { log "not a Debian/Ubuntu system: install FreeCAD, Chromium and PostgreSQL yourself"; return 0; }
    mapfile -t missing < <(missing_apt_packages)
    [ "${#missing[@]}" -eq 0 ] && return 0
    if [ "$(id -u)" -ne 0 ]; then
        log "missing Debian packages: ${missing[*]} (run as root, or: sudo apt-get install -y ${missing[*]})"
        return 0
    fi
    log "installing Debian packages: ${missing[*]}"
    DEBIAN_FRONTEND=noninteractive apt-get update -q
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}"
}

ensure_venv() {
    local stamp="$venv/.arbench-installed" want
    # the build inputs: the metadata, and the C extension's setup and sources (a stale .so would be used)
    want="$(cat pyproject.toml setup.py $(find skills -name '*.c' | sort) 2>/dev/null | sha256sum | cut -d' ' -f1)"
    if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then return 0; fi
    log "creating the virtual environment in .venv"
    [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
    "$venv/bin/python" -m pip install -q --upgrade pip
    "$venv/bin/python" -m pip install -q -e ".[test]"
    printf '%s' "$want" > "$stamp"
}

# psql as the postgres user, from / (that user may not be allowed into this checkout).
as_postgres() { (cd / && runuser -u postgres -- "$@"); }

# Starts Debian's PostgreSQL cluster on 127.0.0.1 and exports ARBENCH_TEST_POSTGRES_URL for the suite.
ensure_postgres() {
    [ "$(id -u)" -eq 0 ] || { log "not root: the PostgreSQL run is skipped unless ARBENCH_TEST_POSTGRES_URL is set"; return 0; }
    command -v pg_lsclusters >/dev/null || return 0
    local version
    version="$(ls /usr/lib/postgresql | sort -V | tail -n1)"
    pg_lsclusters -h | grep -q "^$version main" || pg_createcluster "$version" main >/dev/null
    pg_ctlcluster "$version" main start >/dev/null 2>&1 || true  # already running is fine
    local port
    port="$(pg_lsclusters -h | awk -v v="$version" '$1==v && $2=="main" {print $3}')"
    local tries
    for tries in $(seq 1 30); do pg_isready -q -h 127.0.0.1 -p "$port" && break; sleep 1; done
    pg_isready -q -h 127.0.0.1 -p "$port" || { log "PostgreSQL did not start on 127.0.0.1:$port"; return 1; }
    as_postgres psql -q -p "$port" -tc "SELECT 1 FROM pg_roles WHERE rolname='arbench'" | grep -q 1 || \
        as_postgres psql -q -p "$port" -c "CREATE ROLE arbench LOGIN PASSWORD 'arbench' CREATEDB"
    export ARBENCH_TEST_POSTGRES_URL="postgresql+psycopg://arbench:arbench@127.0.0.1:$port/postgres"
    log "PostgreSQL $version on 127.0.0.1:$port"
}

cmd="${1:-}"
shift || true
case "$cmd" in
    demo)
        ensure_system_packages
        ensure_venv
        exec "$venv/bin/arbench" demo "$@"
        ;;
    test)
        ensure_system_packages
        ensure_venv
        ensure_postgres
        "$venv/bin/python" -m playwright --version >/dev/null 2>&1 || true
        exec "$venv/bin/python" -m pytest "$@"
        ;;
    setup)
        ensure_system_packages
        ensure_venv
        ;;
    *)
        echo "usage: ./run.sh demo | test [pytest args] | setup" >&2
        exit 2
        ;;
esac
