"""Shell lines in the whole-system guest through Debian's qemu-guest-agent (a virtio-serial
port, JSON): the kernel console stays a plain log, and nothing writes to ttyAMA0, which
the serial getty would hang up. Every command and its output goes to agent.log."""
import base64
import json
import os
import random
import socket
import time

from machine import Failure

PATH = "export PATH=/usr/sbin:/usr/bin:/sbin:/bin LC_ALL=C.UTF-8 SYSTEMD_PAGER= SYSTEMD_COLORS=0; "


class Agent:
    def __init__(self, path, folder):
        self.path = path
        self.log = open(os.path.join(folder, "agent.log"), "a")
        self.sock, self.buffer = None, b""

    def connect(self, vm, timeout):
        """Waits for the guest's agent (it starts when udev sees the port) and syncs with it:
        a 0xFF byte resets its parser, guest-sync-delimited skips stale replies."""
        deadline = time.monotonic() + timeout
        while self.sock is None:
            s = socket.socket(socket.AF_UNIX)
            try:
                s.connect(self.path)
                self.sock = s
            except OSError:
                s.close()
                self._check(vm, deadline, "no agent socket from QEMU")
                time.sleep(0.1)
        while True:
            token = random.randrange(1, 2**31)
            self._send(b"\xff" + self._request("guest-sync-delimited", id=token))
            try:
                while self._read(5).get("return") != token:
                    pass
                return
            except socket.timeout:
                self._check(vm, deadline, f"the guest agent did not answer within {timeout} s")

    @staticmethod
    def _check(vm, deadline, why):
        if vm.proc.poll() is not None:
            raise Failure(f"QEMU ended (status {vm.proc.returncode}) while waiting for the guest agent")
        if time.monotonic() > deadline:
            raise Failure(why)

    @staticmethod
    def _request(execute, **arguments):
        return json.dumps({"execute": execute, "arguments": arguments}).encode() + b"\n"

    def _send(self, data):
        self.sock.sendall(data)

    def _read(self, timeout):
        self.sock.settimeout(timeout)
        while True:
            line, sep, rest = self.buffer.partition(b"\n")
            if sep:
                self.buffer = rest
                try:
                    return json.loads(line.replace(b"\xff", b"").decode())
                except ValueError:
                    continue
            chunk = self.sock.recv(65536)
            if not chunk:
                raise Failure("the guest agent's socket closed")
            self.buffer += chunk

    def call(self, execute, timeout=30, **arguments):
        self._send(self._request(execute, **arguments))
        reply = self._read(timeout)
        if "error" in reply:
            raise Failure(f"guest agent {execute}: {reply['error'].get('desc', reply['error'])}")
        return reply.get("return")

    def sh(self, line, timeout=60, check=True):
        """Runs a shell line as root in the guest; returns (exit status, stdout + stderr)."""
        began = time.monotonic()
        pid = self.call("guest-exec", path="/bin/sh", arg=["-c", PATH + line], **{"capture-output": True})["pid"]
        while True:
            status = self.call("guest-exec-status", pid=pid)
            if status["exited"]:
                break
            if time.monotonic() - began > timeout:
                raise Failure(f"guest: '{line}' still running after {timeout} s")
            time.sleep(0.2)
        out = b"".join(base64.b64decode(status.get(k, "")) for k in ("out-data", "err-data")).decode("utf-8", "replace")
        code = status.get("exitcode", 128 + status.get("signal", 0))
        self.log.write(f"$ {line}\n{out}[exit {code}, {time.monotonic() - began:.1f} s]\n")
        self.log.flush()
        if check and code != 0:
            raise Failure(f"guest: '{line}' exited {code}:\n{out.strip()[-2000:]}")
        return code, out

    def out(self, line, timeout=60):
        return self.sh(line, timeout)[1]

    def close(self):
        if self.sock:
            self.sock.close()
        self.sock = None
        self.log.close()
