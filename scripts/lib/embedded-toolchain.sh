# shellcheck shell=bash
# Toolchain selection for the bare-metal Cortex-M4F target (thumbv7em-none-eabihf).
#
# Sourced by scripts/build-embedded and scripts/run-firmware-smoke; not meant to be run.
#
# Two ways to get a `core` for the target:
#   rustup  - the rustup toolchain has the target installed
#             (`rustup target add thumbv7em-none-eabihf`): plain `cargo build --target`.
#   debian  - otherwise (e.g. rustup cannot download targets): Debian 12's rustc-web /
#             cargo-web 1.96 rebuild `core` from the rust-web-src package with
#             `-Zbuild-std=core` (unlocked by RUSTC_BOOTSTRAP=1). Debian's rustc has
#             sysroot /usr and finds the sources at /usr/lib/rustlib/src/rust by itself.
#             Debian's cargo/rustc are called by absolute path, because rustup's proxies
#             in ~/.cargo/bin usually come first on PATH.
#
# Either way the checkout's own path is mapped to `tiltsim` in what the compiler records
# (--remap-path-prefix, added to the caller's CARGO_ENCODED_RUSTFLAGS or RUSTFLAGS): the
# firmware/ workspace reaches fdm-core and fbw as path dependencies outside it, whose
# panic locations would otherwise hold the absolute path of the build machine's checkout
# (scripts/lib/firmware.sh checks the images hold none). The images still differ between
# checkouts: cargo's hashes of those dependencies, and so their symbol names, cover
# their absolute path (README "No checkout path in the images").
#
# After `embedded_select_toolchain`:
#   EMBEDDED_MODE            rustup | debian
#   EMBEDDED_CARGO[@]        command prefix that runs the selected cargo (with its env)
#   EMBEDDED_BUILD_STD[@]    extra cargo flags (-Zbuild-std=core in debian mode)
#   EMBEDDED_TARGET          thumbv7em-none-eabihf
# Helpers: embedded_apt_ensure PKG..., embedded_log MSG..., embedded_die MSG...

EMBEDDED_TARGET=thumbv7em-none-eabihf
EMBEDDED_REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
EMBEDDED_DEBIAN_PACKAGES=(rustc-web cargo-web rust-web-src lld)
EMBEDDED_DEBIAN_CARGO=/usr/bin/cargo
EMBEDDED_DEBIAN_RUSTC=/usr/bin/rustc
EMBEDDED_MODE=
EMBEDDED_CARGO=()
EMBEDDED_BUILD_STD=()
_embedded_apt_updated=0

embedded_log() { printf '[%s] %s\n' "${0##*/}" "$*" >&2; }
embedded_die() { printf '[%s] ERROR: %s\n' "${0##*/}" "$*" >&2; exit 1; }

# Install the given Debian packages if any is missing (apt-get update at most once).
embedded_apt_ensure() {
    local missing=() pkg
    for pkg in "$@"; do
        if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed'; then
            missing+=("$pkg")
        fi
    done
    if ((${#missing[@]} == 0)); then
        return 0
    fi

    command -v apt-get >/dev/null || embedded_die "missing packages ${missing[*]} and no apt-get"
    local sudo=()
    if ((EUID != 0)); then
        command -v sudo >/dev/null || embedded_die "missing packages ${missing[*]}; run as root"
        sudo=(sudo)
    fi
    embedded_log "installing Debian packages: ${missing[*]}"
    if ((_embedded_apt_updated == 0)); then
        "${sudo[@]}" apt-get update
        _embedded_apt_updated=1
    fi
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y "${missing[@]}"
}

# True if rustup exists and its active toolchain has the target's standard library.
embedded_rustup_has_target() {
    command -v rustup >/dev/null 2>&1 &&
        rustup target list --installed 2>/dev/null | grep -qx "$EMBEDDED_TARGET"
}

# The caller's compiler flags (CARGO_ENCODED_RUSTFLAGS, else RUSTFLAGS split at spaces)
# and the checkout's path remapped, as one CARGO_ENCODED_RUSTFLAGS value.
embedded_rustflags() {
    local flags=() flag
    if [[ -n ${CARGO_ENCODED_RUSTFLAGS:-} ]]; then
        IFS=$'\x1f' read -r -a flags <<<"$CARGO_ENCODED_RUSTFLAGS"
    elif [[ -n ${RUSTFLAGS:-} ]]; then
        read -r -a flags <<<"$RUSTFLAGS"
    fi
    flags+=("--remap-path-prefix=$EMBEDDED_REPO=tiltsim")
    local IFS=$'\x1f'
    printf '%s' "${flags[*]}"
}

embedded_select_toolchain() {
    local rustflags
    rustflags=$(embedded_rustflags)
    if embedded_rustup_has_target; then
        EMBEDDED_MODE=rustup
        EMBEDDED_CARGO=(env CARGO_ENCODED_RUSTFLAGS="$rustflags" cargo)
        EMBEDDED_BUILD_STD=()
    else
        EMBEDDED_MODE=debian
        embedded_apt_ensure "${EMBEDDED_DEBIAN_PACKAGES[@]}"
        [[ -x $EMBEDDED_DEBIAN_CARGO && -x $EMBEDDED_DEBIAN_RUSTC ]] ||
            embedded_die "Debian cargo/rustc not found at $EMBEDDED_DEBIAN_CARGO, $EMBEDDED_DEBIAN_RUSTC"
        local src
        src="$("$EMBEDDED_DEBIAN_RUSTC" --print sysroot)/lib/rustlib/src/rust/library/core"
        [[ -f $src/Cargo.toml ]] ||
            embedded_die "rust sources for -Zbuild-std not found at $src (package rust-web-src)"
        "$EMBEDDED_DEBIAN_RUSTC" --print target-list | grep -qx "$EMBEDDED_TARGET" ||
            embedded_die "$EMBEDDED_DEBIAN_RUSTC does not know $EMBEDDED_TARGET"
        EMBEDDED_CARGO=(env CARGO_ENCODED_RUSTFLAGS="$rustflags" RUSTC="$EMBEDDED_DEBIAN_RUSTC"
            RUSTC_BOOTSTRAP=1 "$EMBEDDED_DEBIAN_CARGO")
        EMBEDDED_BUILD_STD=(-Zbuild-std=core)
    fi
    embedded_log "toolchain: $EMBEDDED_MODE ($("${EMBEDDED_CARGO[@]}" --version), $(
        if [[ $EMBEDDED_MODE == debian ]]; then "$EMBEDDED_DEBIAN_RUSTC" --version; else rustc --version; fi
    ))"
}

# Run a command and fail if it changed the given lock file (guards the host build's
# Cargo.lock against a newer cargo rewriting it; cargo is also run with --locked).
embedded_run_keeping_lock() {
    local lock=$1
    shift
    local before after
    before=$(sha256sum "$lock")
    "$@"
    after=$(sha256sum "$lock")
    [[ $before == "$after" ]] || embedded_die "$lock was modified by: $*"
}
