#!/usr/bin/env bash
# One-command setup for qsn3d (idempotent; seconds when nothing is missing).
#
# 1. Debian packages: what a SWI-Prolog build needs, and what open3d needs at run time.
# 2. SWI-Prolog >= 9.1.12: the system swipl when new enough, otherwise Debian 13's
#    source package built into .local/swipl (ignored by git, reused by later runs).
# 3. A virtualenv in .venv with janus-swi built against that SWI-Prolog and the project.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
LOCAL="$ROOT/.local"
PREFIX="$LOCAL/swipl"
VENV="$ROOT/.venv"
PYTHON="${PYTHON:-python3}"
MIN_SWIPL=90112          # 9.1.12, the first release janus-swi builds against
SOURCE_SUITE=trixie      # Debian 13, whose swi-prolog source package is 9.2.x

log() { printf 'setup: %s\n' "$*" >&2; }

DEB_PACKAGES=(cmake ninja-build gcc g++ make pkg-config curl ca-certificates
              libgmp-dev zlib1g-dev libreadline-dev libedit-dev libpcre2-dev
              libyaml-dev libssl-dev libarchive-dev uuid-dev libncurses-dev
              libusb-1.0-0 libgl1 libgomp1 libegl1 chromium fonts-dejavu-core)

missing_debs() {
    local p missing=()
    for p in "${DEB_PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
    done
    echo "${missing[@]:-}"
}

install_debs() {
    local missing
    missing="$(missing_debs)"
    [ -z "$missing" ] && return 0
    log "installing Debian packages: $missing"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    # shellcheck disable=SC2086
    apt-get install -y -qq --no-install-recommends $missing >/dev/null
}

swipl_version_of() {  # prints e.g. 90209, or nothing
    "$1" --dump-runtime-variables 2>/dev/null | sed -n 's/^PLVERSION="\([0-9]*\)";/\1/p'
}

find_swipl() {  # prints the swipl to use, or nothing
    local candidate v
    for candidate in "$PREFIX/bin/swipl" "$(command -v swipl 2>/dev/null || true)"; do
        [ -n "$candidate" ] && [ -x "$candidate" ] || continue
        v="$(swipl_version_of "$candidate")"
        if [ -n "$v" ] && [ "$v" -ge "$MIN_SWIPL" ]; then echo "$candidate"; return 0; fi
    done
}

archive_uri() {  # the Debian archive URI that the machine's own sources already name
    local uri
    uri="$( (cat /etc/apt/sources.list.d/*.sources 2>/dev/null || true) \
            | sed -n 's/^URIs:[[:space:]]*//p' | tr ' ' '\n' \
            | grep -E '/debian/?$' | head -n1)"
    if [ -z "$uri" ]; then
        uri="$( (cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null || true) \
                | awk '$1=="deb"||$1=="deb-src"{for(i=2;i<=NF;i++) if($i ~ /^(https?|file):/){print $i; break}}' \
                | grep -E '/debian/?$' | head -n1)"
    fi
    echo "${uri:-http://deb.debian.org/debian}"
}

fetch_swipl_source() {  # prints the path of the .orig.tar.gz
    local apt_dir="$LOCAL/apt" uri keyring
    uri="$(archive_uri)"
    keyring=/usr/share/keyrings/debian-archive-keyring.gpg
    mkdir -p "$apt_dir/lists/partial" "$apt_dir/archives/partial" "$LOCAL/src"
    printf 'Types: deb-src\nURIs: %s\nSuites: %s\nComponents: main\nSigned-By: %s\n' \
        "$uri" "$SOURCE_SUITE" "$keyring" > "$apt_dir/qsn3d.sources"
    local opts=(-o "Dir::Etc::SourceList=/dev/null" -o "Dir::Etc::SourceParts=$apt_dir"
                -o "Dir::State::Lists=$apt_dir/lists" -o "Dir::Cache=$apt_dir"
                -o "Dir::Cache::archives=$apt_dir/archives" -o "Debug::NoLocking=1")
    log "fetching the swi-prolog source index for $SOURCE_SUITE from $uri"
    apt-get "${opts[@]}" update -qq >&2
    # --print-uris lists every file of the source package with its hash; take only the .orig.tar.*
    local line url name size hash
    line="$(apt-get "${opts[@]}" source --print-uris swi-prolog 2>/dev/null | grep -E "\.orig\.tar\.(gz|xz|bz2)'" | head -n1)"
    [ -n "$line" ] || { log "no swi-prolog source package found in $SOURCE_SUITE"; exit 1; }
    # shellcheck disable=SC2086
    set -- $line
    url="${1//\'/}"; name="$2"; size="$3"; hash="${4#SHA256:}"
    if [ ! -f "$LOCAL/src/$name" ]; then
        log "downloading $name ($size bytes)"
        curl -fsSL --retry 3 -o "$LOCAL/src/$name.part" "$url"
        mv "$LOCAL/src/$name.part" "$LOCAL/src/$name"
    fi
    if [[ "$4" == SHA256:* ]]; then
        echo "$hash  $LOCAL/src/$name" | sha256sum -c --status || { log "checksum mismatch for $name"; rm -f "$LOCAL/src/$name"; exit 1; }
    fi
    echo "$LOCAL/src/$name"
}

build_swipl() {
    local tarball src build
    tarball="$(fetch_swipl_source)"
    src="$LOCAL/src/swipl-src"
    build="$LOCAL/src/swipl-build"
    rm -rf "$src" "$build"
    mkdir -p "$src" "$build"
    tar -xf "$tarball" -C "$src" --strip-components=1
    log "building SWI-Prolog into $PREFIX (about 2 minutes on 2 cores)"
    cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
        -DCMAKE_INSTALL_PREFIX="$PREFIX" \
        -DSWIPL_PACKAGES_X=OFF -DSWIPL_PACKAGES_JAVA=OFF -DSWIPL_PACKAGES_ODBC=OFF \
        -DSWIPL_PACKAGES_BDB=OFF -DBUILD_TESTING=OFF -DINSTALL_DOCUMENTATION=OFF \
        -DUSE_TCMALLOC=OFF >"$LOCAL/swipl-cmake.log" 2>&1 \
        || { tail -n 30 "$LOCAL/swipl-cmake.log" >&2; exit 1; }
    ninja -C "$build" install >"$LOCAL/swipl-build.log" 2>&1 \
        || { tail -n 30 "$LOCAL/swipl-build.log" >&2; exit 1; }
    rm -rf "$src" "$build"
}

ensure_swipl() {
    SWIPL="$(find_swipl)"
    if [ -z "$SWIPL" ]; then
        build_swipl
        SWIPL="$(find_swipl)"
        [ -n "$SWIPL" ] || { log "SWI-Prolog build did not produce a usable swipl"; exit 1; }
    fi
    mkdir -p "$LOCAL"
    # The bridge reads this to point the embedded engine at its own home (SWI_HOME_DIR).
    "$SWIPL" --dump-runtime-variables | sed -n 's/^PLBASE="\(.*\)";/\1/p' > "$LOCAL/swipl-home.new"
    echo "$SWIPL" > "$LOCAL/swipl-path.new"
    mv "$LOCAL/swipl-home.new" "$LOCAL/swipl-home"
    mv "$LOCAL/swipl-path.new" "$LOCAL/swipl-path"
}

pip_quietly() {  # pip with its chatter in a log, shown only when it fails
    if ! "$VENV/bin/python" -m pip "$@" >"$LOCAL/pip.log" 2>&1; then
        grep -v '^WARNING: Location' "$LOCAL/pip.log" | tail -n 30 >&2
        exit 1
    fi
}

ensure_venv() {
    local stamp="$VENV/.qsn3d-stamp" want home
    want="$(cat "$ROOT/pyproject.toml" "$LOCAL/swipl-path" | sha256sum | cut -c1-16)"
    home="$(cat "$LOCAL/swipl-home")"
    # janus must start in its own SWI-Prolog's home, whatever other SWI-Prolog is installed.
    if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] \
       && SWI_HOME_DIR="$home" "$VENV/bin/python" -c 'import janus_swi' 2>/dev/null; then
        return 0
    fi
    [ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
    log "installing Python packages into .venv"
    pip_quietly install -q --upgrade pip
    # janus-swi compiles against the SWI-Prolog named by $SWIPL; rebuild it when that changes.
    SWIPL="$(cat "$LOCAL/swipl-path")" pip_quietly install -q --no-cache-dir \
        --force-reinstall --no-deps --no-binary janus-swi 'janus-swi>=1.5'
    SWIPL="$(cat "$LOCAL/swipl-path")" pip_quietly install -q -e "$ROOT[dev]"
    echo "$want" > "$stamp"
}

ensure_postgresql() {  # the tests' PostgreSQL server (tests/postgres_support.py); never fatal
    compgen -G '/usr/lib/postgresql/*/bin/initdb' >/dev/null && return 0
    command -v initdb >/dev/null 2>&1 && return 0
    [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 || return 0
    log "installing Debian's postgresql (for the PostgreSQL store's tests)"
    export DEBIAN_FRONTEND=noninteractive
    { apt-get update -qq && apt-get install -y -qq --no-install-recommends postgresql; } >/dev/null 2>&1 \
        || log "postgresql could not be installed: the PostgreSQL store's tests will be skipped"
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
    install_debs
    ensure_postgresql
    ensure_swipl
    ensure_venv
fi
