# Sourced by postinst_test.sh and kiosk_test.sh: stand-ins for systemctl,
# deb-systemd-helper, deb-systemd-invoke, udevadm and id in $work/bin, which write each
# call to $work/calls and keep a pretend machine in $root (SPHEREMAP_TEST_ROOT):
#   default              the default target            enabled/UNIT  an enabled unit
#   active/UNIT          a running unit                dsh           deb-systemd-helper's record
#   run/systemd/system   systemd is running            uid           what `id -u` says
#   etc/systemd/system/display-manager.service         the display manager's alias
# deb-systemd-helper as init-system-helpers 1.65 does it: the first enable enables (its
# preset), later ones add nothing, was-enabled is true with no record.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
root=$work/root
export SPHEREMAP_TEST_ROOT="$root"
mkdir "$work/bin"
stub() {  # stub NAME BODY: a shell script on PATH that logs its call, then runs BODY
    printf '#!/bin/sh\necho "%s $*" >>"%s/calls"\nr=%s\n%s\n' "$1" "$work" "$root" "$2" >"$work/bin/$1"
    chmod +x "$work/bin/$1"
}
stub systemctl '
for a; do case $a in --*) ;; *) set -- "$@" "$a" ;; esac; shift; done
alias=$r/etc/systemd/system/display-manager.service
case $1 in
get-default) cat "$r/default" ;;
set-default) echo "$2" >"$r/default" ;;
is-enabled) if [ "$2" = display-manager.service ]; then test -L "$alias"; else test -e "$r/enabled/$2"; fi ;;
enable) touch "$r/enabled/$2" ;;
disable) rm -f "$r/enabled/$2"; t=$(readlink "$alias"); [ "${t##*/}" != "$2" ] || rm "$alias" ;;
is-active) test -e "$r/active/$2" ;;
start | restart) touch "$r/active/$2" ;;
stop) rm -f "$r/active/$2" ;;
esac'
stub deb-systemd-helper '
[ "$1" = --quiet ] && shift
case $1 in
debian-installed) test -e "$r/dsh" ;;
was-enabled) test ! -e "$r/dsh" || test -e "$r/enabled/$2" ;;
enable) test -e "$r/dsh" || touch "$r/enabled/$2" "$r/dsh" ;;
update-state) touch "$r/dsh" ;;
esac'
stub deb-systemd-invoke '
if [ -e "$r/enabled/$2" ] || [ -e "$r/active/$2" ]; then touch "$r/active/$2"
else echo "$2 is a disabled or a static unit not running, not starting it." >&2; fi'
stub udevadm ''
stub id 'cat "$r/uid"'
export PATH="$work/bin:$PATH"

machine() {  # machine TARGET [DISPLAY_MANAGER]: a fresh pretend machine, systemd running
    rm -rf "$root" "$work/calls"
    mkdir -p "$root/enabled" "$root/active" "$root/run/systemd/system" "$root/etc/systemd/system"
    echo "$1" >"$root/default"
    echo 0 >"$root/uid"
    touch "$work/calls"
    if [ -n "${2:-}" ]; then
        ln -s "/lib/systemd/system/$2" "$root/etc/systemd/system/display-manager.service"
        touch "$root/active/$2"
    fi
}
fail() { echo "FAIL: $*"; exit 1; }
