"""Open a local HTML page in headless Chromium and report what a person would see.

Talks the DevTools protocol over ``--remote-debugging-pipe`` (file descriptors 3 and 4, JSON
messages ended by NUL), so it needs nothing but the ``chromium`` binary. Used by the report's
browser test and by ``benchmarks/bench_report.py``.
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--remote-debugging-pipe")
CANDIDATES = ("chromium", "chromium-browser", "google-chrome")

# forces the lazily loaded images to load, then waits for every image of the page
_ALL_IMAGES = """
(async () => {
  const images = [...document.images];
  images.forEach(i => { i.loading = 'eager'; });
  await Promise.all(images.map(i => i.complete ? i.decode().catch(() => null)
      : new Promise(r => { i.addEventListener('load', r); i.addEventListener('error', r); })));
  return JSON.stringify({total: images.length,
      broken: images.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute('src'))});
})()
"""
_PAINTED = """
new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r('true'))))
"""
# polls a condition every 100 ms until it is true or the time is up; its last value, as JSON
_POLL = """
(async () => {
  const end = Date.now() + %(ms)d;
  let value = null;
  while (Date.now() < end) {
    try { value = (%(condition)s); } catch (e) { value = null; }
    if (value) break;
    await new Promise(r => setTimeout(r, 100));
  }
  return JSON.stringify(value);
})()
"""
_TIMES = """
JSON.stringify((() => {
  const nav = performance.getEntriesByType('navigation')[0];
  const paint = performance.getEntriesByName('first-contentful-paint')[0];
  return {dom_ready_ms: nav.domContentLoadedEventEnd, load_ms: nav.loadEventEnd,
          first_paint_ms: paint ? paint.startTime : null, images: document.images.length};
})())
"""


def find_chromium() -> str | None:
    """The Chromium binary on PATH, or None."""
    return next((shutil.which(c) for c in CANDIDATES if shutil.which(c)), None)


@dataclass
class PageVisit:
    """What happened when a page was opened: errors, images, timings, a screenshot."""

    errors: list = field(default_factory=list)
    images: int = 0
    broken: list = field(default_factory=list)
    times: dict = field(default_factory=dict)
    screenshot: bytes = b""
    wall_load_s: float = 0.0
    until: object = None
    value: object = None


class _Browser:
    def __init__(self, binary: str, width: int, height: int):
        self.profile = tempfile.mkdtemp(prefix="nm_chromium_")
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()

        def plumb():  # the child's fd 3 reads commands, fd 4 writes replies
            a, b = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.process = subprocess.Popen(
            [binary, *FLAGS, f"--user-data-dir={self.profile}", f"--window-size={width},{height}",
             "about:blank"], preexec_fn=plumb, close_fds=False,  # only fds 3 and 4 are inheritable
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_child_r)
        os.close(from_child_w)
        self._buffer = b""
        self._next_id = 0
        self.events = []

    def _read_message(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not select.select([self._from_child], [], [], remaining)[0]:
                raise TimeoutError("Chromium did not answer in time")
            chunk = os.read(self._from_child, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the DevTools pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 60.0) -> dict:
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._to_child, json.dumps(message).encode("utf-8") + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_for(self, method: str, timeout: float = 60.0) -> dict:
        for i, event in enumerate(self.events):
            if event.get("method") == method:
                return self.events.pop(i)
        deadline = time.monotonic() + timeout
        while True:
            event = self._read_message(deadline)
            if event.get("method") == method:
                return event
            self.events.append(event)

    def close(self) -> None:
        try:
            self.send("Browser.close", timeout=10)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        for fd in (self._to_child, self._from_child):
            os.close(fd)
        shutil.rmtree(self.profile, ignore_errors=True)


def _evaluate(browser: _Browser, session: str, expression: str, timeout: float = 120.0):
    result = browser.send("Runtime.evaluate", {"expression": expression, "awaitPromise": True,
                                               "returnByValue": True}, session, timeout=timeout)
    if "exceptionDetails" in result:
        raise RuntimeError(f"page script failed: {result['exceptionDetails']}")
    return json.loads(result["result"]["value"])


def visit(page: Path, *, width: int = 1400, height: int = 1000, load_all_images: bool = True,
          full_page: bool = False, binary: str | None = None, query: str = "",
          until: str | None = None, timeout: float = 60.0, evaluate: str | None = None) -> PageVisit:
    """Open ``page`` (a local HTML file) in headless Chromium and look at it.

    Returns the console errors, uncaught exceptions and failed loads (``errors``), the number
    of images and those that did not load (after forcing the lazy ones), the page's own timings
    (``dom_ready_ms``, ``load_ms``, ``first_paint_ms`` from the Performance API), the wall time
    from navigation to the load event, and a PNG screenshot of the first screen (of the whole
    page with ``full_page``), taken after every image loaded and was painted when
    ``load_all_images``. ``query`` is appended to the page's URL (``?q=...``); ``until`` is a
    JavaScript expression polled after the load event until it is true (a search that fills
    the page from a script), for at most ``timeout`` seconds; its last value is ``out.until``.
    ``value``: what the JavaScript expression ``evaluate`` returns (a JSON text, decoded),
    evaluated after the images.
    """
    binary = binary or find_chromium()
    if binary is None:
        raise FileNotFoundError("chromium not found")
    browser = _Browser(binary, width, height)
    try:
        target = next(t for t in browser.send("Target.getTargets")["targetInfos"] if t["type"] == "page")
        session = browser.send("Target.attachToTarget", {"targetId": target["targetId"],
                                                         "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            browser.send(f"{domain}.enable", session=session)
        browser.send("Emulation.setDeviceMetricsOverride", {"width": width, "height": height,
                                                            "deviceScaleFactor": 1, "mobile": False}, session)
        start = time.perf_counter()
        browser.send("Page.navigate", {"url": Path(page).resolve().as_uri() + query}, session)
        browser.wait_for("Page.loadEventFired")
        out = PageVisit(wall_load_s=time.perf_counter() - start)
        if until:
            out.until = _evaluate(browser, session, _POLL % {"condition": until, "ms": int(timeout * 1000)},
                                  timeout=timeout + 10)
        out.times = _evaluate(browser, session, _TIMES)
        if load_all_images:
            images = _evaluate(browser, session, _ALL_IMAGES)
            out.images, out.broken = images["total"], images["broken"]
            _evaluate(browser, session, _PAINTED)  # the decoded images on screen, even under load
        if evaluate:
            out.value = _evaluate(browser, session, evaluate)
        out.screenshot = base64.b64decode(browser.send("Page.captureScreenshot", {"format": "png"},
                                                       session)["data"])
        if full_page:
            size = browser.send("Page.getLayoutMetrics", session=session)["cssContentSize"]
            clip = {"x": 0, "y": 0, "width": size["width"], "height": size["height"], "scale": 1}
            out.screenshot = base64.b64decode(browser.send(
                "Page.captureScreenshot", {"format": "png", "clip": clip, "captureBeyondViewport": True},
                session)["data"])
        browser.send("Runtime.evaluate", {"expression": "0"}, session)  # collect pending events
        for event in browser.events:
            method, params = event.get("method"), event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                out.errors.append("console: " + " ".join(str(a.get("value", a.get("description")))
                                                          for a in params.get("args", [])))
            elif method == "Runtime.exceptionThrown":
                out.errors.append("exception: " + params["exceptionDetails"].get("text", ""))
            elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
                out.errors.append(f"log: {params['entry'].get('text')} {params['entry'].get('url', '')}")
        return out
    finally:
        browser.close()
