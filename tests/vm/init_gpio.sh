#!/bin/busybox sh
# PID 1 of the arm64 GPIO test VM (gpio_test.py). Runs gpio-button on the pl061's line 3,
# which QMP system_powerdown drives, with its output on the console (ttyAMA0, the one UART
# of QEMU's virt board: no command channel, the host only watches and uses QMP). Lines
# starting with "@@" are this script's markers.
/bin/busybox mount -t proc proc /proc
/bin/busybox --install -s /bin  # after /proc: it links to /proc/self/exe's target
export PATH=/bin
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t debugfs debugfs /sys/kernel/debug
echo "@@ init uptime=$(cut -d' ' -f1 /proc/uptime)"
# What the kernel made of the board's GPIO: the chips and who holds which line (line 3
# must be free: gpio_keys, which would take it as KEY_POWER, is a module we do not load).
sed 's/^/@@ gpio: /' /sys/kernel/debug/gpio
dmesg -n 1  # no kernel messages between the program's lines
# The error cases first: a line the chip does not have, then (while the real run holds
# line 3) a second request for it, which the kernel refuses as busy.
gpio-button 9030000.pl061 99
echo "@@ missing line exited $?"
# A user outside the gpio group (the chip is root's only here) is told what to do.
chmod 600 /dev/gpiochip0
GPIO_BUTTON_UID=1000 gpio-button 9030000.pl061 3
echo "@@ permission exited $?"
(sleep 3; gpio-button 9030000.pl061 3; echo "@@ busy line exited $?") &
# By label, as docs/platform-notes.md, GPIO advises: the chip's number is the kernel's choice.
gpio-button 9030000.pl061 3
echo "@@ gpio-button exited $?"
poweroff -f
