"""What the VM boots: Debian's own kernel (fetched from the package registry, never
installed) and an uncompressed initramfs made of the host's binaries."""
import hashlib
import os
import re
import shutil
import stat
import subprocess


class Skip(Exception):
    """The test cannot run here (exit status 77), with the reason."""


def skipped(reason):
    """The exit status for a test that cannot run: 77 (ctest's skip), but under CI=true a
    failure, since CI installs everything the VM tests need and a skip there would hide
    that they did not run."""
    if os.environ.get("CI") == "true":
        print(f"vm: FAIL: cannot run under CI=true: {reason}")
        return 1
    print(f"vm: SKIP: {reason}")
    return 77


def _run(args, **kw):
    return subprocess.run(args, check=True, capture_output=True, text=True, **kw).stdout


# --- kernel ------------------------------------------------------------------------------

def fetch_kernel(cache, meta="linux-image-amd64", apt=(), subdir="kernel", modules=True):
    """Returns (vmlinuz, modules folder) of the kernel `meta` depends on now, unpacked under
    cache/<subdir>/. Offline, the newest one fetched before is used. `apt`: extra apt
    options (another architecture's private package lists); modules=False unpacks only
    /boot (no modules, no depmod) and returns None for the modules folder."""
    base = os.path.join(cache, subdir)
    os.makedirs(base, exist_ok=True)
    try:
        depends = _run(["apt-cache", *apt, "depends", meta])
        package = re.search(r"Depends: (linux-image-[0-9]\S*)", depends).group(1)
        show = _run(["apt-cache", *apt, "show", "--no-all-versions", package])
        version = re.search(r"^Version: (\S+)", show, re.M).group(1)
    except (OSError, subprocess.CalledProcessError, AttributeError) as e:
        package = version = None
        print(f"vm: cannot resolve {meta} with apt-cache ({e}); trying the cache")
    if package:
        folder = os.path.join(base, f"{package}_{version}")
        if not os.path.exists(os.path.join(folder, "ok")):
            _unpack_kernel(package, version, folder, apt, modules)
            for old in os.listdir(base):  # one kernel is enough; they are ~400 MB unpacked
                if old != os.path.basename(folder):
                    shutil.rmtree(os.path.join(base, old), ignore_errors=True)
    else:
        done = sorted(d for d in os.listdir(base) if os.path.exists(os.path.join(base, d, "ok")))
        if not done:
            raise Skip(f"no kernel: apt-cache cannot resolve {meta} and none is cached")
        folder = os.path.join(base, done[-1])
    boot = os.path.join(folder, "root/boot")
    vmlinuz = os.path.join(boot, next(n for n in os.listdir(boot) if n.startswith("vmlinuz-")))
    release = os.path.basename(vmlinuz)[len("vmlinuz-"):]
    return vmlinuz, os.path.join(folder, "root/lib/modules", release) if modules else None


def _unpack_kernel(package, version, folder, apt=(), modules=True):
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    print(f"vm: fetching {package} {version} from the package registry")
    try:
        _run(["apt-get", *apt, "download", f"{package}={version}"], cwd=folder)
    except subprocess.CalledProcessError as e:
        shutil.rmtree(folder)
        raise Skip(f"apt-get download {package} failed: {e.stderr.strip()[-300:]}")
    deb = os.path.join(folder, next(n for n in os.listdir(folder) if n.endswith(".deb")))
    root = os.path.join(folder, "root")
    if modules:
        _run(["dpkg-deb", "-x", deb, root])
    else:  # only the kernel image: the modules are ~400 MB unpacked
        os.makedirs(root)
        tar = subprocess.Popen(["dpkg-deb", "--fsys-tarfile", deb], stdout=subprocess.PIPE)
        _run(["tar", "-x", "-C", root, "./boot"], stdin=tar.stdout)
        tar.stdout.close()
        if tar.wait():
            raise subprocess.CalledProcessError(tar.returncode, ["dpkg-deb", "--fsys-tarfile", deb])
    os.remove(deb)
    if modules:
        release = os.listdir(os.path.join(root, "lib/modules"))[0]
        _run(["depmod", "-b", root, release])  # the package ships no modules.dep
    open(os.path.join(folder, "ok"), "w").close()


def module_name(path):
    """"virtio_blk" for .../virtio-blk.ko, .ko.xz (Debian 13 compresses its modules) or .ko.zst."""
    return os.path.basename(path).split(".ko")[0].replace("-", "_")


def module_order(modules, names):
    """Module files in load order (dependencies first) for the given module names."""
    deps, by_name = {}, {}
    with open(os.path.join(modules, "modules.dep")) as f:
        for line in f:
            path, _, rest = line.partition(":")
            deps[path] = rest.split()
            by_name[module_name(path)] = path
    order = []

    def visit(path):
        if path not in order:
            for dep in deps[path]:
                visit(dep)
            order.append(path)

    for name in names:
        visit(by_name[name.replace("-", "_")])
    return [os.path.join(modules, p) for p in order]


# --- initramfs ---------------------------------------------------------------------------

def ldd(paths):
    """Every shared library the given ELF files load, transitively (as ldd resolves them)."""
    found = set()
    for path in paths:
        out = subprocess.run(["ldd", path], capture_output=True, text=True).stdout
        found.update(re.findall(r"(?:=>\s+|^\s*)(/\S+)\s+\(0x", out, re.M))
    return found


def soname_path(soname):
    """Where the host's dynamic linker finds a library (x86-64)."""
    out = _run(["ldconfig", "-p"])
    m = re.search(rf"^\s*{re.escape(soname)} \(libc6,x86-64\) => (\S+)", out, re.M)
    if not m:
        raise Skip(f"{soname} is not installed (see scripts/install-deps)")
    return m.group(1)


class Initramfs:
    """A newc cpio written by hand: it needs no root for /dev/console, no staging copy of
    ~200 MB, and keeps the host files' mtimes (the kernel restores them:
    CONFIG_INITRAMFS_PRESERVE_MTIME=y, which the texture cache key relies on)."""

    def __init__(self):
        self.entries = {}  # guest path -> (kind, payload, mode, mtime)
        self.inodes = {}  # (st_dev, st_ino) -> guest path: hard links become symlinks

    def dir(self, path):
        parent = os.path.dirname(path)
        if parent != path:
            self.dir(parent)
        self.entries.setdefault(path, ("dir", None, 0o755, 0))

    def data(self, path, content, mode=0o644):
        self.dir(os.path.dirname(path))
        self.entries[path] = ("data", content.encode() if isinstance(content, str) else content, mode, 0)

    def file(self, path, host):
        self.dir(os.path.dirname(path))
        st = os.stat(host)
        first = self.inodes.setdefault((st.st_dev, st.st_ino), path)
        if first != path:
            self.entries[path] = ("symlink", first.encode(), 0o777, 0)
        else:
            self.entries[path] = ("file", host, stat.S_IMODE(st.st_mode), int(st.st_mtime))

    def node(self, path, major, minor):
        self.dir(os.path.dirname(path))
        self.entries[path] = ("char", (major, minor), 0o600, 0)

    def mirror(self, path):
        """Puts a host file at the same path in the guest, with the symlinks on the way
        (/lib -> usr/lib, libfoo.so.1 -> libfoo.so.1.2.3), so sonames resolve as on the host."""
        head = "/"
        parts = os.path.normpath(path).strip("/").split("/")
        for i, part in enumerate(parts):
            here = os.path.join(head, part)
            if os.path.islink(here):
                target = os.readlink(here)
                self.entries.setdefault(here, ("symlink", target.encode(), 0o777, 0))
                self.mirror(os.path.normpath(os.path.join(head, target)))
                head = os.path.realpath(here)
            elif i == len(parts) - 1 and not os.path.isdir(here):
                self.file(here, here)
            else:
                self.entries.setdefault(here, ("dir", None, 0o755, 0))
                head = here

    def key(self):
        """Hash of everything that goes in, from the files' size and mtime (not content)."""
        h = hashlib.sha256()
        for path in sorted(self.entries):
            kind, payload, mode, mtime = self.entries[path]
            h.update(f"{path}\0{kind}\0{mode}\0{mtime}\0".encode())
            if kind == "file":
                st = os.stat(payload)
                h.update(f"{payload}\0{st.st_size}\0{st.st_mtime_ns}\0".encode())
            else:
                h.update(repr(payload).encode())
        return h.hexdigest()[:16]

    def write(self, out):
        tmp = out + ".tmp"
        with open(tmp, "wb") as f:
            for ino, path in enumerate(sorted(self.entries), 1):  # sorted: parents first
                kind, payload, mode, mtime = self.entries[path]
                size, rdev = 0, (0, 0)
                ftype = {"dir": stat.S_IFDIR, "symlink": stat.S_IFLNK, "char": stat.S_IFCHR}.get(kind, stat.S_IFREG)
                if kind == "file":
                    size = os.path.getsize(payload)
                elif kind in ("data", "symlink"):
                    size = len(payload)
                elif kind == "char":
                    rdev = payload
                self._header(f, path.lstrip("/") or ".", ino, ftype | mode, mtime, size, rdev)
                if kind == "file":
                    with open(payload, "rb") as src:
                        shutil.copyfileobj(src, f, 1 << 20)
                elif kind in ("data", "symlink"):
                    f.write(payload)
                f.write(b"\0" * (-size % 4))
            self._header(f, "TRAILER!!!", 0, 0, 0, 0, (0, 0))
        os.replace(tmp, out)

    @staticmethod
    def _header(f, name, ino, mode, mtime, size, rdev):
        fields = (ino, mode, 0, 0, 1, mtime, size, 0, 0, rdev[0], rdev[1], len(name) + 1, 0)
        header = b"070701" + b"".join(b"%08X" % x for x in fields) + name.encode() + b"\0"
        f.write(header + b"\0" * (-len(header) % 4))
