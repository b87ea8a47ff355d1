"""The real `towerscan serve` on a free port and a TCP proxy that breaks connections, for
the Python client's tests (as tests/e2e/ServerProcess does for the C++ ones)."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import threading
import time
from pathlib import Path
from typing import Optional

BINARY = os.environ.get("TOWERSCAN_BINARY", "build/towerscan")
LISTENING = "listening on http://127.0.0.1:"


class Server:
    """`towerscan serve --port 0 --data-dir DIR/var --token TOKEN ARGS…`, stopped by stop()."""

    def __init__(self, folder: Path, token: str, *args: str) -> None:
        self.data_dir = folder / "var"
        self.out = folder / "serve.out"
        self.err = folder / "serve.err"
        with open(self.out, "wb") as out, open(self.err, "wb") as err:
            self.process = subprocess.Popen(
                [BINARY, "serve", "--port", "0", "--data-dir", str(self.data_dir), "--token",
                 token, *args], stdout=out, stderr=err)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            text = self.out.read_text()
            port = re.search(re.escape(LISTENING) + r"(\d+).*\n", text)
            if port:
                self.port = int(port.group(1))
                self.url = f"http://127.0.0.1:{self.port}"
                return
            if self.process.poll() is not None:
                raise RuntimeError(f"towerscan serve exited at start: {self.err.read_text()}")
            time.sleep(0.02)
        self.stop()
        raise RuntimeError(f"towerscan serve printed no port: {self.err.read_text()}")

    def stop(self) -> None:
        """SIGTERM, then SIGKILL after 20 s."""
        self.process.terminate()
        try:
            self.process.wait(20)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def synth_pair(folder: Path, points: int = 200000) -> tuple[Path, Path]:
    """`towerscan synth FOLDER --points N --seed 1`: segment N's and N+1's scans."""
    subprocess.run([BINARY, "synth", str(folder), "--points", str(points), "--seed", "1"],
                   check=True, capture_output=True)
    return folder / "upper.ply", folder / "lower.ply"


class CuttingProxy:
    """Forwards 127.0.0.1:port to the server. Its first connection is broken: after
    ``cut_after`` bytes from the client (mid-request), or, with ``drop_answer``, once the
    server starts answering (the request was handled, the client never hears). Later
    connections pass through."""

    def __init__(self, target_port: int, cut_after: Optional[int] = None,
                 drop_answer: bool = False) -> None:
        self.target_port = target_port
        self.cut_after = cut_after
        self.drop_answer = drop_answer
        self.broken = 0
        self.connections = 0
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.url = f"http://127.0.0.1:{self.port}"
        threading.Thread(target=self.accept, daemon=True).start()

    def close(self) -> None:
        self.listener.close()

    def accept(self) -> None:
        while True:
            try:
                client, _ = self.listener.accept()
            except OSError:
                return
            first = self.connections == 0
            self.connections += 1
            upstream = socket.create_connection(("127.0.0.1", self.target_port))
            pair = (client, upstream)
            threading.Thread(target=self.pump, args=(client, upstream, pair,
                                                     self.cut_after if first else None),
                             daemon=True).start()
            threading.Thread(target=self.pump, args=(upstream, client, pair, None,
                                                     first and self.drop_answer),
                             daemon=True).start()

    def pump(self, source: socket.socket, sink: socket.socket,
             pair: tuple[socket.socket, socket.socket], limit: Optional[int],
             drop: bool = False) -> None:
        sent = 0
        try:
            while True:
                data = source.recv(65536)
                if not data:
                    break
                if drop or (limit is not None and sent + len(data) > limit):
                    if limit is not None:
                        sink.sendall(data[:limit - sent])
                    self.broken += 1
                    break
                sink.sendall(data)
                sent += len(data)
        except OSError:
            pass
        for end in pair:
            try:
                end.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            end.close()
