"""A small headless-Chromium driver for the report.html test (and the docs screenshot).

Chromium runs with ``--remote-debugging-pipe``: DevTools protocol messages are JSON, each ended
by a NUL byte, read by the browser from fd 3 and written to fd 4 (a shell ``exec`` maps the
child's stdin/stdout onto those, so no fd juggling happens in this process). Pages come from a
localhost HTTP server with byte-range support (browsers fetch video in ranges).

    python tests/populate/cdp_chromium.py RUN_DIR OUT.png   # serve RUN_DIR, load report.html, screenshot
"""
from __future__ import annotations

import base64
import contextlib
import functools
import http.server
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Iterator

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--autoplay-policy=no-user-gesture-required", "--mute-audio", "--window-size=1200,1500",
         "--remote-debugging-pipe")


def find_chromium() -> str | None:
    """Path of the Chromium binary (Debian's ``chromium``), or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


class _RangeHandler(http.server.SimpleHTTPRequestHandler):
    """Static files with ``Range: bytes=a-b`` answered as 206 (quiet log)."""

    def log_message(self, *args) -> None:
        pass

    def send_head(self):
        rng = self.headers.get("Range")
        path = Path(self.translate_path(self.path))
        if not rng or not rng.startswith("bytes=") or not path.is_file():
            return super().send_head()
        size = path.stat().st_size
        start_s, _, end_s = rng[len("bytes="):].partition("-")
        start = int(start_s) if start_s else 0
        end = min(int(end_s) if end_s else size - 1, size - 1)
        f = open(path, "rb")
        f.seek(start)
        self.send_response(206)
        self.send_header("Content-Type", self.guess_type(str(path)))
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Content-Range", f"bytes {start}-{end}/{size}")
        self.send_header("Content-Length", str(end - start + 1))
        self.end_headers()
        return _Slice(f, end - start + 1)


class _Slice:
    """A file object that reads at most ``n`` bytes (what ``copyfile`` sends for a range)."""

    def __init__(self, f, n: int) -> None:
        self.f, self.left = f, n

    def read(self, size: int = -1) -> bytes:
        size = self.left if size < 0 else min(size, self.left)
        data = self.f.read(size)
        self.left -= len(data)
        return data

    def close(self) -> None:
        self.f.close()


@contextlib.contextmanager
def serve(folder: Path) -> Iterator[str]:
    """Serve ``folder`` on 127.0.0.1 (a free port); yields the base URL."""
    handler = functools.partial(_RangeHandler, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


class Browser:
    """Headless Chromium over the DevTools pipe: one page, attached in flat session mode."""

    def __init__(self, binary: str) -> None:
        self._profile = tempfile.mkdtemp(prefix="scenesit-chromium-")
        cmd = [binary, *FLAGS, f"--user-data-dir={self._profile}", "about:blank"]
        self._proc = subprocess.Popen(["sh", "-c", 'exec "$@" 3<&0 4>&1 0</dev/null 1>/dev/null', "sh", *cmd],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        self._id, self._buffer, self.session = 0, b"", None
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]

    def call(self, method: str, params: dict | None = None, *, timeout: float = 30.0) -> dict:
        """Send one command (to the page's session once attached) and return its result."""
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if self.session is not None and not method.startswith(("Target.", "Browser.")):
            msg["sessionId"] = self.session
        self._proc.stdin.write(json.dumps(msg).encode() + b"\0")
        self._proc.stdin.flush()
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            reply = self._read()
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
        raise TimeoutError(f"{method}: no reply in {timeout} s")

    def _read(self) -> dict:
        while b"\0" not in self._buffer:
            chunk = os.read(self._proc.stdout.fileno(), 1 << 16)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page."""
        return self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True})["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 30.0):
        """Poll an expression until it is truthy; returns its value (raises TimeoutError)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.2)
        raise TimeoutError(f"{expression!r} stayed false for {timeout} s")

    def screenshot(self, path: Path) -> None:
        """Write a PNG of the whole page."""
        data = self.call("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True})["data"]
        Path(path).write_bytes(base64.b64decode(data))

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.call("Browser.close", timeout=5)
        with contextlib.suppress(Exception):
            self._proc.wait(timeout=10)
        if self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def check_report(folder: Path, screenshot: Path | None = None, *, binary: str | None = None) -> dict:
    """Load ``folder/report.html`` from a localhost server; wait until the video plays and the plot
    has loaded; return what the page says (``video``, ``videoTime``, ``plot``, the plot's size)."""
    binary = binary or find_chromium()
    if binary is None:
        raise RuntimeError("chromium not found: install Debian's chromium (scripts/setup.sh does, as root)")
    with serve(folder) as url, Browser(binary) as browser:
        browser.call("Page.enable")
        browser.call("Page.navigate", {"url": f"{url}/report.html"})
        browser.wait_for("document.readyState === 'complete' && document.body.dataset.plot === 'loaded'")
        state = browser.wait_for("(['playing', 'error', 'none'].includes(document.body.dataset.video)) && "
                                 "Object.assign({}, document.body.dataset)", timeout=45)
        state["plot_size"] = browser.evaluate("[document.getElementById('plot').naturalWidth, "
                                              "document.getElementById('plot').naturalHeight]")
        if screenshot is not None:
            browser.evaluate("document.getElementById('video') && document.getElementById('video').pause()")
            browser.screenshot(screenshot)
    return state


if __name__ == "__main__":
    print(json.dumps(check_report(Path(sys.argv[1]), Path(sys.argv[2]))))
