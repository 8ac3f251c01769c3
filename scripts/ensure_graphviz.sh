#!/usr/bin/env bash
# Make sure the Graphviz `dot` program is on PATH.
#
# hyauto renders mode diagrams with Graphviz.  Writing `.dot` text needs
# nothing, but turning it into SVG/PNG/PDF needs the `dot` program, which is a
# system package, not a Python one.  This script installs it with apt-get when
# it is missing (directly as root, through `sudo -n` otherwise).
#
# It never fails the build: when `dot` cannot be installed it prints what to
# do and exits 0, because everything except image rendering works without it
# (tests that need `dot` skip themselves).
#
# Environment:
#   HYAUTO_SKIP_APT=1   never call the package manager, only report.
set -uo pipefail

log()  { printf '==> %s\n' "$*"; }
warn() { printf 'warning: %s\n' "$*" >&2; }

have_dot() { command -v dot >/dev/null 2>&1; }

give_up() {
    warn "$1"
    warn "Graphviz 'dot' is not available, so diagrams can only be written as .dot text"
    warn "(e.g. 'hyauto render FILE.ha -o out.dot'); tests that need 'dot' will be skipped."
    warn "To get SVG/PNG output, install Graphviz and re-run:"
    warn "    Debian/Ubuntu: sudo apt-get install graphviz"
    warn "    Fedora:        sudo dnf install graphviz"
    warn "    macOS:         brew install graphviz"
    exit 0
}

# Run a command as root: directly when we are root, else via non-interactive
# sudo (-n: fail instead of prompting for a password; CI has no stdin).
as_root() {
    if [ "$(id -u)" -eq 0 ]; then
        "$@"
    elif command -v sudo >/dev/null 2>&1; then
        sudo -n "$@"
    else
        return 127
    fi
}

if have_dot; then
    log "Graphviz found: $(command -v dot)"
    exit 0
fi

log "Graphviz 'dot' not found; trying to install it"

if [ "${HYAUTO_SKIP_APT:-0}" = 1 ]; then
    give_up "HYAUTO_SKIP_APT=1: not installing system packages."
fi
if ! command -v apt-get >/dev/null 2>&1; then
    give_up "no apt-get on this system, cannot install Graphviz automatically."
fi
if [ "$(id -u)" -ne 0 ] && ! command -v sudo >/dev/null 2>&1; then
    give_up "not root and sudo is not installed, cannot run apt-get."
fi

# env(1) carries the settings through sudo, which resets the environment.
# The lock timeout waits for a concurrent apt/dpkg (e.g. unattended-upgrades)
# instead of failing at once.
apt=(env DEBIAN_FRONTEND=noninteractive apt-get -q -o DPkg::Lock::Timeout=300)

if ! as_root "${apt[@]}" update; then
    give_up "'apt-get update' failed (no network, no root rights, or sudo needs a password)."
fi
if ! as_root "${apt[@]}" install -y graphviz; then
    give_up "'apt-get install -y graphviz' failed."
fi

hash -r
if ! have_dot; then
    give_up "graphviz was installed but 'dot' is still not on PATH ($PATH)."
fi
log "Graphviz installed: $(command -v dot)"
exit 0
