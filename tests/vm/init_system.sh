#!/bin/busybox sh
# The whole-system guest's initrd (system_test.py): loads the few modules the root disk
# needs (listed in /modules/order, dependencies first), mounts /dev/vda and hands over to
# systemd. Debian's own initrd would take over 12 minutes to build under qemu-user.
bb=/bin/busybox
$bb mount -t proc proc /proc
$bb mount -t sysfs sysfs /sys
$bb mount -t devtmpfs devtmpfs /dev
for m in $($bb cat /modules/order); do
    $bb insmod "/modules/$m" || echo "@@ initrd: insmod $m failed"
done
i=0
while [ ! -b /dev/vda ] && [ $i -lt 300 ]; do $bb usleep 100000; i=$((i + 1)); done
$bb mkdir -p /newroot
if ! $bb mount -t ext4 -o ro /dev/vda /newroot; then
    echo "@@ initrd: cannot mount /dev/vda"
    $bb poweroff -f
fi
echo "@@ initrd: root mounted, starting systemd"
$bb umount /proc /sys
$bb mount --move /dev /newroot/dev
exec $bb switch_root /newroot /sbin/init
