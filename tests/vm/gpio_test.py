#!/usr/bin/env python3
"""Buttons on GPIO end to end, on arm64: boots Debian's arm64 kernel in QEMU's virt board
(TCG, acpi=off, so the pl061 GPIO controller comes from the device tree and QMP
system_powerdown pulses its line 3: high, then low ~100 ms later) and runs gpio-button,
spheremap's own GPIO source and button state machine (gpio_button.cpp) cross-built static
for arm64. Each system_powerdown must give exactly one NextEnvironment action; the second
one proves an edge was seen, not a level stuck high; the third is made while gpio-button
does not read for 15 s (a loop busy with a cold decode) and must count all the same.

Everything arm64 comes from Debian's package registry through a private apt state under
<cache>/apt-arm64 (the host's dpkg architectures are not touched): the kernel, busybox-static
and libgpiod-dev (its libgpiod.a). With --libgpiod-suite trixie, libgpiod-dev comes from
Debian 13 instead (libgpiod 2), so the 2.x source is the one built and tested on a real
kernel. Exit status: 0 pass, 1 fail, 77 skip. Run folder: <cache>/run-gpio[-SUITE]/
(serial.log, qemu.log)."""
import argparse
import glob
import os
import pwd
import re
import shutil
import subprocess
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import guest  # noqa: E402
from machine import VM, Failure, failed  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
# acpi=off: booted with UEFI firmware and ACPI, QEMU's virt board has no pl061 at all (the
# power button is an ACPI GED event). With -kernel and no firmware it makes no difference.
MACHINE = ["-machine", "virt,acpi=off", "-cpu", "cortex-a57", "-accel", "tcg,thread=multi",
           "-smp", "2", "-m", "512", "-display", "none"]
SOURCES = ["tests/vm/gpio_button.cpp", "platform/input_gpio.cpp", "app/show/buttons.cpp", "app/show/show.cpp",
           "app/core/reactor.cpp"]
# platform/gpio_chip.hpp's implementation for the libgpiod API version, as CMake picks it.
GPIO_CHIP_SOURCES = {1: "platform/gpio_chip_v1.cpp", 2: "platform/gpio_chip_v2.cpp"}
DEBIAN_MIRROR = "http://deb.debian.org/debian"  # what the host's apt uses
LISTS_MAX_AGE = 24 * 3600  # refresh the arm64 package lists once a day
ACTION = re.compile(r"^gpio-button: action (\S+)\n", re.M)  # \n: never a half-written line


class Arm64Packages:
    """arm64 (or ARCH) .debs fetched and unpacked under cache/ARCH[-SUITE]/<package>_<version>/root,
    from the host's sources (or Debian's SUITE) with package lists of our own."""

    def __init__(self, cache, suite=None, arch="arm64"):
        self.cache = cache
        self.base = os.path.join(cache, arch + (f"-{suite}" if suite else ""))
        state = os.path.join(cache, f"apt-{arch}" + (f"-{suite}" if suite else ""))
        for d in ("lists/partial", "cache/archives/partial"):
            os.makedirs(os.path.join(state, d), exist_ok=True)
        status = os.path.join(state, "status")  # empty: nothing "installed", so nothing is held back
        open(status, "a").close()
        self.lists = os.path.join(state, "lists")
        sources = []
        if suite:
            with open(os.path.join(state, "sources.list"), "w") as f:
                f.write(f"deb {DEBIAN_MIRROR} {suite} main\n")
            sources = ["-o", f"Dir::Etc::SourceList={state}/sources.list", "-o", "Dir::Etc::SourceParts=/nonexistent"]
        self.options = [*sources, "-o", f"APT::Architecture={arch}", "-o", f"APT::Architectures={arch}",
                        "-o", f"Dir::State::Lists={self.lists}", "-o", f"Dir::Cache={state}/cache",
                        "-o", f"Dir::State::status={status}",
                        # downloads as ourselves: apt's _apt user may not reach this folder
                        "-o", f"APT::Sandbox::User={pwd.getpwuid(os.getuid()).pw_name}"]

    def update(self):
        stamp = os.path.join(self.lists, "updated")
        if os.path.exists(stamp) and time.time() - os.path.getmtime(stamp) < LISTS_MAX_AGE:
            return
        t = time.monotonic()
        r = subprocess.run(["apt-get", *self.options, "-q", "update"], capture_output=True, text=True)
        fetched = re.search(r"Fetched (.*) in", r.stdout)
        print(f"vm: arm64 package lists: {fetched.group(1) if fetched else 'up to date'} "
              f"({time.monotonic() - t:.1f} s, status {r.returncode})")
        if r.returncode:  # offline: what was fetched before, or the cached packages, still do
            print("vm: apt-get update (arm64): " + (r.stderr or r.stdout).strip()[-500:])
        else:
            open(stamp, "w").close()

    def fetch(self, package):
        """The unpacked root of the package's candidate version; offline, the newest cached."""
        base = self.base
        os.makedirs(base, exist_ok=True)
        r = subprocess.run(["apt-cache", *self.options, "show", "--no-all-versions", package],
                           capture_output=True, text=True)
        m = re.search(r"^Version: (\S+)", r.stdout, re.M)
        if not m:
            done = sorted(glob.glob(os.path.join(base, f"{package}_*", "ok")))
            if not done:
                raise guest.Skip(f"arm64 {package}: not in the package lists and not cached "
                                 f"({r.stderr.strip()[-200:]})")
            return os.path.join(os.path.dirname(done[-1]), "root")
        folder = os.path.join(base, f"{package}_{m.group(1).replace(':', '%3a')}")
        if not os.path.exists(os.path.join(folder, "ok")):
            shutil.rmtree(folder, ignore_errors=True)
            os.makedirs(folder)
            t = time.monotonic()
            r = subprocess.run(["apt-get", *self.options, "download", f"{package}={m.group(1)}"],
                               cwd=folder, capture_output=True, text=True)
            debs = glob.glob(os.path.join(folder, "*.deb"))
            if r.returncode or not debs:
                shutil.rmtree(folder)
                raise guest.Skip(f"apt-get download {package} (arm64) failed: {r.stderr.strip()[-300:]}")
            print(f"vm: fetched arm64 {package} {m.group(1)}: {os.path.getsize(debs[0]) / 1e6:.2f} MB "
                  f"({time.monotonic() - t:.1f} s)")
            subprocess.run(["dpkg-deb", "-x", debs[0], os.path.join(folder, "root")], check=True)
            os.remove(debs[0])
            for old in glob.glob(os.path.join(base, f"{package}_*")):
                if old != folder:
                    shutil.rmtree(old, ignore_errors=True)
            open(os.path.join(folder, "ok"), "w").close()
        return os.path.join(folder, "root")


def cross_build(source, cache, gpiod):
    """gpio-button for arm64, static (the guest has no libraries), rebuilt when a source,
    a header or libgpiod.a is newer."""
    cxx = shutil.which("aarch64-linux-gnu-g++")
    if not cxx:
        raise guest.Skip("aarch64-linux-gnu-g++ not found (install g++-aarch64-linux-gnu: scripts/install-deps)")
    library = os.path.join(gpiod, "usr/lib/aarch64-linux-gnu/libgpiod.a")
    with open(os.path.join(gpiod, "usr/lib/aarch64-linux-gnu/pkgconfig/libgpiod.pc")) as f:
        version = re.search(r"^Version: *(\d+)", f.read(), re.M)
    sources = SOURCES + [GPIO_CHIP_SOURCES[int(version.group(1))]]
    out = os.path.join(cache, f"gpio-button-arm64-v{version.group(1)}")
    inputs = ([os.path.join(source, s) for s in sources] + [library] +
              glob.glob(os.path.join(source, "app/*/*.hpp")) + glob.glob(os.path.join(source, "platform/*.hpp")))
    if os.path.exists(out) and os.path.getmtime(out) >= max(os.path.getmtime(p) for p in inputs):
        print(f"vm: {os.path.basename(out)} is up to date")
        return out
    # The arm64 package's own gpiod.h: the host's /usr/include would bring the host's libc headers.
    command = [cxx, "-std=c++20", "-O2", "-Wall", "-Wextra", "-static",
               *[a for m in ("core", "show") for a in ("-I", os.path.join(source, "app", m))],
               "-I", os.path.join(source, "platform"),
               "-I", os.path.join(gpiod, "usr/include"),
               *[os.path.join(source, s) for s in sources], library, "-o", out + ".tmp"]
    t = time.monotonic()
    r = subprocess.run(command, capture_output=True, text=True)
    if r.returncode:
        raise Failure(f"cross build failed:\n{' '.join(command)}\n{r.stderr.strip()[-3000:]}")
    with open(out + ".tmp", "rb") as f:
        header = f.read(20)
    if header[:4] != b"\x7fELF" or int.from_bytes(header[18:20], "little") != 183:  # EM_AARCH64
        raise Failure("the cross build did not produce an arm64 ELF")
    os.replace(out + ".tmp", out)
    if r.stderr.strip():
        print("vm: cross build warnings:\n" + r.stderr.strip()[-3000:])
    print(f"vm: cross-built {os.path.basename(out)} with {sources[-1]} ({os.path.getsize(out) / 2**20:.1f} MiB, static) "
          f"in {time.monotonic() - t:.1f} s")
    return out


def build_initramfs(cache, busybox, program):
    root = guest.Initramfs()
    root.file("/bin/busybox", busybox)
    root.file("/bin/gpio-button", program)
    for d in ("/proc", "/sys", "/dev", "/tmp"):
        root.dir(d)
    root.node("/dev/console", 5, 1)  # the kernel opens it for init before devtmpfs is mounted
    with open(os.path.join(HERE, "init_gpio.sh")) as f:
        root.data("/init", f.read(), 0o755)
    path = os.path.join(cache, f"initramfs-gpio-{root.key()}.cpio")
    if not os.path.exists(path):
        for old in glob.glob(os.path.join(cache, "initramfs-gpio-*.cpio")):
            os.remove(old)
        root.write(path)
    return path


def press(vm, number, busy=False):
    """One system_powerdown: exactly one NextEnvironment, then the release edge. busy: made
    while gpio-button is not reading (after its second release), so press and release wait
    in the kernel's queue and are read together, long after."""
    if busy:
        vm.wait_for(r"^gpio-button: busy for \d+ s", 30)
        time.sleep(1)
    mark = vm.log_size()
    t = time.monotonic()
    vm.qmp("system_powerdown")
    m = vm.wait_for(ACTION.pattern + "|^@@ gpio-button exited.*", 60, mark)
    seen = time.monotonic() - t
    if m.group(0).startswith("@@"):
        raise Failure(f"gpio-button ended after press {number}:\n{vm.log(mark).strip()}")
    vm.wait_for(r"^gpio-button: edge released", 10, mark)  # QEMU lowers the line ~100 ms later
    time.sleep(0.5)  # past the release's debounce: a second (wrong) action would be here by now
    log = vm.log(mark)
    actions = ACTION.findall(log)
    if actions != ["NextEnvironment"]:
        raise Failure(f"press {number}: actions {actions}, expected exactly one NextEnvironment:\n{log.strip()}")
    latency = re.search(r"gpio-button: ([\d.]+) ms from the press edge", log)
    print(f"vm: press {number}: action NextEnvironment seen {seen * 1000:.0f} ms after QMP system_powerdown "
          f"(in the guest: {latency.group(1) if latency else '?'} ms from the press edge)")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--source", default=os.path.normpath(os.path.join(HERE, "../..")), help="source tree")
    p.add_argument("--cache", help="default: <source>/.cache/vm")
    p.add_argument("--libgpiod-suite", help="the Debian suite libgpiod-dev comes from (trixie: libgpiod 2); "
                   "default: the host's")
    args = p.parse_args()
    began = time.monotonic()
    source = os.path.abspath(args.source)
    cache = os.path.abspath(args.cache or os.path.join(source, ".cache/vm"))
    folder = os.path.join(cache, "run-gpio" + (f"-{args.libgpiod_suite}" if args.libgpiod_suite else ""))
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    vm = None
    try:
        qemu = shutil.which("qemu-system-aarch64")
        if not qemu:
            raise guest.Skip("qemu-system-aarch64 not found (install qemu-system-arm: scripts/install-deps)")
        if not shutil.which("aarch64-linux-gnu-g++"):  # before any download
            raise guest.Skip("aarch64-linux-gnu-g++ not found (install g++-aarch64-linux-gnu: scripts/install-deps)")
        packages = Arm64Packages(cache)
        packages.update()
        t = time.monotonic()
        # The pl061 is built into Debian's arm64 kernel: no modules needed, only /boot.
        kernel, _ = guest.fetch_kernel(cache, "linux-image-arm64", packages.options, "kernel-arm64", modules=False)
        busybox = os.path.join(packages.fetch("busybox-static"), "bin/busybox")
        gpiod_packages = packages
        if args.libgpiod_suite:
            gpiod_packages = Arm64Packages(cache, args.libgpiod_suite)
            gpiod_packages.update()
        gpiod = gpiod_packages.fetch("libgpiod-dev")
        print(f"vm: arm64 kernel {os.path.basename(kernel)}, busybox, libgpiod-dev ready ({time.monotonic() - t:.1f} s)")
        program = cross_build(source, cache, gpiod)
        initrd = build_initramfs(cache, busybox, program)

        t = time.monotonic()
        vm = VM(qemu, kernel, initrd, folder, machine=MACHINE, console="ttyAMA0", control=False)
        init = vm.wait_for(r"^@@ init uptime=(\S+)", 120)
        boot = time.monotonic() - t
        m = vm.wait_for(r"^gpio-button: ready.*\n|^@@ gpio-button exited.*", 60)
        if m.group(0).startswith("@@"):
            raise Failure("gpio-button did not start:\n" + "\n".join(
                line for line in vm.log().splitlines() if line.startswith(("gpio-button", "@@"))))
        print(f"vm: boot {boot:.1f} s (QEMU start to init; guest uptime {init.group(1)} s); "
              f"{m.group(0).strip()} {time.monotonic() - t:.1f} s after QEMU start")
        for line in re.findall(r"^@@ gpio: (.*\S)", vm.log(), re.M):
            print("vm: guest gpio: " + line)
        # The error cases: one line each naming the line, and a non-zero exit.
        for case, words in (("missing line", ("GPIO line 99", "8 lines")), ("permission", ("no permission", "'gpio' group")),
                            ("busy line", ("is busy", "held by"))):
            exited = vm.wait_for(rf"^@@ {case} exited (\d+)", 60)
            said = [l for l in vm.log().splitlines() if l.startswith("gpio-button:") and words[0] in l]
            if exited.group(1) == "0" or len(said) != 1 or not all(w in said[0] for w in words):
                raise Failure(f"{case}: expected one line with {words} and a failure exit, got {said} / {exited.group(0)}")
            print(f"vm: {case}: {said[0]}")
        press(vm, 1)
        press(vm, 2)
        press(vm, 3, busy=True)
        vm.quit()
        print(f"vm: PASS gpio: boot {boot:.1f} s, whole test {time.monotonic() - began:.1f} s")
        return 0
    except guest.Skip as e:
        return guest.skipped(e)
    except (Failure, subprocess.CalledProcessError, OSError, ValueError) as e:
        return failed("gpio", e, vm, folder, began)
    finally:
        if vm:
            vm.kill()


if __name__ == "__main__":
    sys.exit(main())
