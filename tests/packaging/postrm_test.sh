#!/bin/sh
# The package's postrm (debian/spheremap.postrm), run as dpkg runs it but under a
# DPKG_ROOT of the test's own: `remove` keeps the cache and the state, `purge` leaves
# nothing under /var/cache/spheremap, /var/lib/spheremap or /var/lib/spheremap-kiosk.
# Usage: postrm_test.sh SOURCE_DIR.
set -eu
source_dir=$1
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
plant() {
    mkdir -p "$root/var/cache/spheremap/mesa" "$root/var/lib/spheremap/screenshots" "$root/var/lib/other" \
        "$root/var/lib/spheremap-kiosk"
    echo entry >"$root/var/cache/spheremap/0123456789abcdef.rgba"
    echo shader >"$root/var/cache/spheremap/mesa/index"
    echo picture >"$root/var/lib/spheremap/screenshots/spheremap-1.png"
    echo theirs >"$root/var/lib/other/keep"
    printf 'graphical.target\n/lib/systemd/system/lightdm.service\n' >"$root/var/lib/spheremap-kiosk/desktop"
}
plant
DPKG_ROOT=$root sh "$source_dir/debian/spheremap.postrm" remove
if [ ! -f "$root/var/cache/spheremap/0123456789abcdef.rgba" ] || [ ! -f "$root/var/lib/spheremap/screenshots/spheremap-1.png" ] ||
    [ ! -f "$root/var/lib/spheremap-kiosk/desktop" ]; then
    echo "FAIL: postrm remove took the cache or the state (only purge may)"
    exit 1
fi
DPKG_ROOT=$root sh "$source_dir/debian/spheremap.postrm" purge
if [ -e "$root/var/cache/spheremap" ] || [ -e "$root/var/lib/spheremap" ] || [ -e "$root/var/lib/spheremap-kiosk" ]; then
    echo "FAIL: postrm purge left:"
    find "$root/var/cache/spheremap" "$root/var/lib/spheremap" "$root/var/lib/spheremap-kiosk" 2>/dev/null
    exit 1
fi
if [ ! -f "$root/var/lib/other/keep" ]; then
    echo "FAIL: postrm purge removed another package's state"
    exit 1
fi
echo "postrm: remove keeps the cache, the state and the kiosk record, purge removes them"
