#!/bin/sh
# The systemd unit (packaging/spheremap.service): `systemd-analyze verify` has nothing
# to say about it, and `systemd-analyze security --offline=true` rates its exposure
# 2.0 or less. Usage: unit_test.sh SOURCE_DIR. Exits 77 (skip) without systemd-analyze.
set -eu
source_dir=$1
unit=$source_dir/packaging/spheremap.service
if ! command -v systemd-analyze >/dev/null; then
    echo "SKIP: systemd-analyze is missing (apt-get install systemd)"
    [ "${CI:-}" = true ] && exit 1  # CI machines have it: a skip there hides a fault
    exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Documentation= names our man pages: let man find them in the source tree.
mkdir -p "$work/man/man1" "$work/man/man5"
cp "$source_dir/packaging/spheremap.1" "$work/man/man1/"
cp "$source_dir/packaging/spheremap.toml.5" "$work/man/man5/"
MANPATH=$work/man systemd-analyze verify "$unit" >"$work/verify" 2>&1 || true
# ExecStart= is /usr/bin/spheremap: absent unless the package is installed here, and
# verify says so; anything else it says is a fault of the unit.
if [ ! -x /usr/bin/spheremap ]; then
    grep -v '^spheremap.service: Command /usr/bin/spheremap is not executable' "$work/verify" >"$work/faults" || true
else
    cp "$work/verify" "$work/faults"
fi
if [ -s "$work/faults" ]; then
    echo "FAIL: systemd-analyze verify $unit:"
    cat "$work/faults"
    exit 1
fi
echo "systemd-analyze verify: clean"

systemd-analyze security --offline=true "$unit" >"$work/security" 2>&1 || true
score=$(sed -n 's/.*Overall exposure level for spheremap.service: \([0-9.]*\).*/\1/p' "$work/security")
if [ -z "$score" ]; then
    echo "FAIL: no exposure level in systemd-analyze security's output:"
    cat "$work/security"
    exit 1
fi
echo "systemd-analyze security: exposure $score"
if ! awk -v s="$score" 'BEGIN { exit !(s <= 2.0) }'; then
    echo "FAIL: exposure $score is above 2.0:"
    grep '✗' "$work/security"
    exit 1
fi
