#!/bin/sh
# The package's postinst (debian/spheremap.postinst) on pretend machines (fake_systemd.sh):
# a first install on a desktop (graphical.target, or a display manager enabled) neither
# enables nor starts the show and says so in one line; on a kiosk it is enabled and
# started after the udev trigger; an upgrade keeps the operator's enable or disable; an
# image being built (DPKG_ROOT) is asked offline and nothing is started.
# Usage: postinst_test.sh SOURCE_DIR.
set -eu
source_dir=$1
. "$source_dir/tests/packaging/fake_systemd.sh"

# The postinst as dh_installdeb makes it: at #DEBHELPER#, dh_installsystemd's code for
# debian/rules' flags (--no-enable or not). Without debhelper, the file as it is.
postinst=$work/postinst
autoscripts=/usr/share/debhelper/autoscripts
snippet=$autoscripts/postinst-systemd-enable
grep -q '^[[:space:]]*dh_installsystemd .*--no-enable' "$source_dir/debian/rules" && snippet=$autoscripts/postinst-systemd-dont-enable
if [ -f "$snippet" ]; then
    sed "s/#UNITFILE#/'spheremap.service'/g" "$snippet" >"$work/snippet"
    sed -e "/^#DEBHELPER#$/{r $work/snippet" -e 'd;}' "$source_dir/debian/spheremap.postinst" >"$postinst"
    with="with ${snippet##*/} at #DEBHELPER#"
else
    cp "$source_dir/debian/spheremap.postinst" "$postinst"
    with="as it is: debhelper is not installed"
fi
configure() {  # configure [OLD_VERSION]: the postinst as dpkg runs it; its output in $work/out
    sh "$postinst" configure "${1:-}" >"$work/out" 2>&1 || fail "postinst configure failed: $(cat "$work/out")"
}
said() { grep -q -- "$1" "$work/out"; }
stays_off() {  # stays_off WHAT: not enabled, not started
    [ ! -e "$root/enabled/spheremap.service" ] || fail "$1: spheremap.service enabled (it would start at the next boot)"
    [ ! -e "$root/active/spheremap.service" ] || fail "$1: spheremap.service started"
}
one_line() {  # one_line WHAT REASON: the postinst said just that, naming the command
    [ "$(wc -l <"$work/out")" = 1 ] || fail "$1: not one line: $(cat "$work/out")"
    said "not started, this machine boots to a desktop ($2); to make it a kiosk: sudo spheremap-kiosk enable" ||
        fail "$1: said: $(cat "$work/out")"
}

machine graphical.target
configure
stays_off "graphical.target"
one_line "graphical.target" "default target graphical.target"
grep -q '^udevadm trigger' "$work/calls" || fail "graphical.target: no udev trigger (the chips keep their group)"

machine multi-user.target lightdm.service
configure
stays_off "a display manager on multi-user.target"
one_line "a display manager on multi-user.target" "display-manager.service is enabled"

machine multi-user.target
configure
[ -e "$root/enabled/spheremap.service" ] || fail "kiosk: spheremap.service not enabled"
[ -e "$root/active/spheremap.service" ] || fail "kiosk: spheremap.service not started"
[ ! -s "$work/out" ] || fail "kiosk: said: $(cat "$work/out")"
order=$(grep -n -e '^udevadm trigger' -e '^deb-systemd-invoke restart spheremap.service' "$work/calls" | cut -d: -f2 | cut -d' ' -f1 | tr '\n' ' ')
[ "$order" = "udevadm deb-systemd-invoke " ] || fail "kiosk: started before the udev trigger (calls: $order)"

# Upgrades: the kiosk above, disabled by its operator; a desktop whose operator enabled it.
rm "$root/enabled/spheremap.service" "$root/active/spheremap.service"
configure 0.1.0
stays_off "upgrade after the operator disabled it"
! said spheremap: || fail "upgrade: said: $(cat "$work/out")"
machine graphical.target
touch "$root/dsh" "$root/enabled/spheremap.service"
configure 0.1.0
[ -e "$root/enabled/spheremap.service" ] || fail "upgrade: an operator's enable on a desktop was undone"
[ -e "$root/active/spheremap.service" ] || fail "upgrade: an enabled spheremap.service was not restarted"
[ ! -s "$work/out" ] || fail "upgrade of an enabled unit: said: $(cat "$work/out")"

# An image being built: its own systemd configuration asked, offline; nothing started.
machine multi-user.target
(export DPKG_ROOT="$work/image"; configure)
grep -q "^systemctl --root=$work/image get-default" "$work/calls" || fail "DPKG_ROOT: the host's default target asked, not the image's"
[ -e "$root/enabled/spheremap.service" ] || fail "DPKG_ROOT on a kiosk image: not enabled"
! grep -q -e '^deb-systemd-invoke' -e '^udevadm' "$work/calls" || fail "DPKG_ROOT: started something on the build machine"
machine multi-user.target
rm -r "$root/run"
configure
[ -e "$root/enabled/spheremap.service" ] || fail "a chroot (no systemd running) on a kiosk image: not enabled"
! grep -q '^deb-systemd-invoke' "$work/calls" || fail "a chroot (no systemd running): deb-systemd-invoke called"

echo "postinst, $with: a desktop gets one line and no show, a kiosk the show after udev, upgrades keep enable and disable"
