#!/bin/sh
# spheremap-kiosk (packaging/spheremap-kiosk) on pretend machines (fake_systemd.sh): it
# refuses to run without root; enable makes a desktop a kiosk (multi-user.target, the
# display manager off, the show enabled, started unless the desktop still runs); disable
# gives back the target and display manager the first enable found.
# Usage: kiosk_test.sh SOURCE_DIR.
set -eu
source_dir=$1
. "$source_dir/tests/packaging/fake_systemd.sh"
kiosk() {  # kiosk ARGS...: its output in $work/out, its exit status in $status
    status=0
    sh "$source_dir/packaging/spheremap-kiosk" "$@" >"$work/out" 2>&1 || status=$?
}
said() { grep -qx -- "$1" "$work/out" || fail "spheremap-kiosk $2: did not say '$1': $(cat "$work/out")"; }
dm=$root/etc/systemd/system/display-manager.service

machine graphical.target lightdm.service
echo 1000 >"$root/uid"
kiosk enable
[ "$status" = 1 ] || fail "enable as a user: exit status $status, not 1"
[ "$(wc -l <"$work/out")" = 1 ] || fail "enable as a user: not one line: $(cat "$work/out")"
grep -q 'needs root: sudo spheremap-kiosk enable$' "$work/out" || fail "enable as a user: said: $(cat "$work/out")"
! grep -q '^systemctl' "$work/calls" || fail "enable as a user: systemctl was called"

# A desktop, its display manager running.
echo 0 >"$root/uid"
kiosk frobnicate
[ "$status" = 2 ] || fail "an unknown command: exit status $status, not 2"
said "usage: spheremap-kiosk enable|disable (man spheremap-kiosk)" frobnicate
kiosk enable
[ "$status" = 0 ] || fail "enable: exit status $status: $(cat "$work/out")"
[ "$(cat "$root/default")" = multi-user.target ] || fail "enable: default target $(cat "$root/default")"
[ ! -L "$dm" ] || fail "enable: display-manager.service still there"
[ -e "$root/enabled/spheremap.service" ] || fail "enable: spheremap.service not enabled"
[ ! -e "$root/active/spheremap.service" ] || fail "enable: started beside the running display manager"
said "default target: multi-user.target (was graphical.target)" enable
said "display manager: lightdm.service disabled" enable
said "spheremap.service: enabled" enable
said "spheremap.service: starts at the next boot (lightdm.service still has the screen): sudo reboot" enable
[ "$(wc -l <"$work/out")" = 4 ] || fail "enable: not one line a step: $(cat "$work/out")"
kiosk enable  # again: the first enable's record stays
rm "$root/active/lightdm.service"  # the reboot it asked for
kiosk disable
[ "$status" = 0 ] || fail "disable: exit status $status: $(cat "$work/out")"
[ "$(cat "$root/default")" = graphical.target ] || fail "disable: default target $(cat "$root/default"), not graphical.target again"
[ "$(readlink "$dm")" = /lib/systemd/system/lightdm.service ] || fail "disable: display-manager.service not back"
[ -e "$root/active/lightdm.service" ] || fail "disable: the display manager not started"
[ ! -e "$root/enabled/spheremap.service" ] || fail "disable: spheremap.service still enabled"
[ ! -e "$root/active/spheremap.service" ] || fail "disable: spheremap.service still running"
said "spheremap.service: stopped and disabled" disable
said "default target: graphical.target again" disable
said "display manager: lightdm.service enabled and started" disable

# graphical.target, no display manager: started at once. In a chroot: at the next boot.
machine graphical.target
kiosk enable
[ -e "$root/active/spheremap.service" ] || fail "enable without a display manager: not started"
said "spheremap.service: started" enable
machine graphical.target
rm -r "$root/run"
kiosk enable
[ "$status" = 0 ] || fail "enable in a chroot: exit status $status: $(cat "$work/out")"
! grep -q -e '^systemctl start' -e '^systemctl is-active' "$work/calls" || fail "enable in a chroot: asked a systemd that is not running"
said "spheremap.service: starts at the next boot (systemd is not running here)" enable

echo "spheremap-kiosk: root only; enable makes a desktop a kiosk, disable gives it back"
