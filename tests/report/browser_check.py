#!/usr/bin/env python3
"""Renders a pickplace report in headless Chromium and checks what a reader would see.

    browser_check.py REPORT.html [--screenshots DIR] [--expect-sections N]

Drives Chromium over the DevTools protocol on a pipe (--remote-debugging-pipe: no port, no
network, nothing but the standard library). Checks: the page loads with no script error, no
console error and no request beyond the file itself and data: URLs; report.js finishes and draws
every figure; every figure's canvas has drawn pixels; a screenshot of each section is not blank.
Exit status 0 when all hold, 1 when one does not, 77 (ctest's skip) without Chromium.
"""

import argparse
import base64
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

SKIP = 77
# The page must finish drawing within this [s].
RENDER_TIMEOUT_S = 30.0
# Screenshots are checked at this scale of the page (smaller decodes faster in pure Python).
CHECK_SCALE = 0.15
# A section's screenshot is blank when fewer of its pixels than this fraction differ from the
# page's background by more than INK_THRESHOLD in some channel, or it has fewer distinct colours
# than MIN_COLOURS (quantised to 32 levels).
MIN_INK_FRACTION = 0.02
INK_THRESHOLD = 40
MIN_COLOURS = 8
# A figure's canvas must have at least this fraction of non-background pixels.
MIN_CANVAS_INK = 0.005
VIEWPORT = (1280, 900)
# Chromium's largest texture: taller pages are screenshot beyond the viewport [px].
MAX_VIEWPORT_HEIGHT = 16384

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-extensions", "--mute-audio", "--hide-scrollbars", "--force-device-scale-factor=1",
    "--remote-debugging-pipe",
]


def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class DevTools:
    """The DevTools protocol over Chromium's pipe: fd 3 in, fd 4 out, NUL-terminated JSON."""

    def __init__(self, chromium, user_data_dir):
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()

        def child_fds():
            # Through fresh descriptors first: a pipe end may itself be 3 or 4.
            read_end, write_end = os.dup(to_chrome_r), os.dup(from_chrome_w)
            os.dup2(read_end, 3)
            os.dup2(write_end, 4)
            os.set_inheritable(3, True)
            os.set_inheritable(4, True)

        self.process = subprocess.Popen(
            [chromium] + CHROMIUM_FLAGS + ["--user-data-dir=" + user_data_dir,
                                           "--window-size=%d,%d" % VIEWPORT, "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            close_fds=False, preexec_fn=child_fds)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._buffer = b""
        self._next_id = 0
        self.events = []

    def _read_message(self, deadline):
        while b"\0" not in self._buffer:
            if time.time() > deadline:
                raise TimeoutError("no answer from Chromium")
            chunk = os.read(self._from_chrome, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method, params=None, session=None, timeout=RENDER_TIMEOUT_S):
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._to_chrome, json.dumps(message).encode() + b"\0")
        deadline = time.time() + timeout
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError("%s: %s" % (method, reply["error"]))
                return reply.get("result", {})
            self.events.append(reply)

    def wait_event(self, method, timeout=RENDER_TIMEOUT_S):
        for e in self.events:
            if e.get("method") == method:
                return e
        deadline = time.time() + timeout
        while True:
            e = self._read_message(deadline)
            self.events.append(e)
            if e.get("method") == method:
                return e

    def close(self):
        try:
            self.call("Browser.close", timeout=5)
        except Exception:
            pass
        try:
            self.process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        os.close(self._to_chrome)
        os.close(self._from_chrome)


def decode_png(data):
    """(width, height, rows of RGB bytes) of an 8-bit RGB or RGBA PNG."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos, idat, width, height, colour = 8, b"", 0, 0, 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            if depth != 8 or colour not in (2, 6):
                raise ValueError("unexpected PNG type %d/%d" % (depth, colour))
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    bpp = 3 if colour == 2 else 4
    raw = zlib.decompress(idat)
    stride = width * bpp
    rows, previous = [], bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if f == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 255
        elif f == 2:
            for i in range(stride):
                line[i] = (line[i] + previous[i]) & 255
        elif f == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + previous[i]) >> 1)) & 255
        elif f == 4:
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b = previous[i]
                c = previous[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        rows.append(bytes(line) if bpp == 3 else bytes(
            b for i, b in enumerate(line) if i % 4 != 3))
        previous = line
    return width, height, rows


def ink(png, background=(255, 255, 255)):
    """(fraction of pixels away from the background, distinct quantised colours)."""
    width, height, rows = decode_png(png)
    inked, colours = 0, set()
    for row in rows:
        for x in range(0, len(row), 3):
            r, g, b = row[x], row[x + 1], row[x + 2]
            if max(abs(r - background[0]), abs(g - background[1]),
                   abs(b - background[2])) > INK_THRESHOLD:
                inked += 1
            colours.add((r >> 3, g >> 3, b >> 3))
    return inked / max(1, width * height), len(colours)


# Run in the page: each section's box and its figures' state, with the share of each canvas's
# pixels that differ from its most common colour.
LAYOUT_SCRIPT = r"""
(() => {
  const canvasInk = (c) => {
    const ctx = c.getContext('2d');
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    const counts = new Map();
    const step = 4 * 3;
    let n = 0;
    for (let i = 0; i < d.length; i += step) {
      const k = (d[i] >> 4) + ',' + (d[i + 1] >> 4) + ',' + (d[i + 2] >> 4) + ',' + (d[i + 3] >> 4);
      counts.set(k, (counts.get(k) || 0) + 1);
      n++;
    }
    let mode = 0;
    counts.forEach((v) => { if (v > mode) mode = v; });
    return n ? 1 - mode / n : 0;
  };
  return Array.from(document.querySelectorAll('section.pp-section')).map((s) => {
    const r = s.getBoundingClientRect();
    return {
      id: s.id, kind: s.dataset.kind,
      x: r.left + window.scrollX, y: r.top + window.scrollY, width: r.width, height: r.height,
      figures: Array.from(s.querySelectorAll('[data-plot]')).map((el) => ({
        plot: el.dataset.plot, key: el.dataset.key, drawn: el.dataset.drawn === 'yes',
        canvases: Array.from(el.querySelectorAll('canvas')).map(canvasInk),
      })),
    };
  });
})()
"""


def evaluate(tools, session, expression):
    result = tools.call("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                             "awaitPromise": True}, session)
    if "exceptionDetails" in result:
        raise RuntimeError("evaluate: %s" % result["exceptionDetails"])
    return result["result"].get("value")


def check(report, screenshots, expect_sections):
    chromium = find_chromium()
    if not chromium:
        print("SKIP: no chromium on PATH (scripts/setup.sh installs Debian's)")
        return SKIP
    failures = []
    user_data = tempfile.mkdtemp(prefix="pp-chromium-")
    tools = DevTools(chromium, user_data)
    try:
        targets = tools.call("Target.getTargets")["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        session = tools.call("Target.attachToTarget",
                             {"targetId": page["targetId"], "flatten": True})["sessionId"]
        for domain in ("Runtime", "Page", "Log", "Network"):
            tools.call(domain + ".enable", session=session)
        tools.call("Emulation.setDeviceMetricsOverride",
                   {"width": VIEWPORT[0], "height": VIEWPORT[1], "deviceScaleFactor": 1,
                    "mobile": False}, session)
        url = "file://" + os.path.abspath(report)
        start = time.time()
        tools.call("Page.navigate", {"url": url}, session)
        tools.wait_event("Page.loadEventFired")
        state = None
        while time.time() - start < RENDER_TIMEOUT_S:
            state = evaluate(tools, session, "window.ppReport ? {done: window.ppReport.done, "
                             "plots: window.ppReport.plots, errors: window.ppReport.errors} : null")
            if state and state["done"]:
                break
            time.sleep(0.05)
        render_s = time.time() - start
        if not state or not state["done"]:
            failures.append("report.js did not finish within %.0f s: %s" % (RENDER_TIMEOUT_S, state))
        elif state["errors"]:
            failures.append("report.js reported errors: %s" % state["errors"])

        # A viewport as tall as the page: the section screenshots need no re-layout beyond it.
        page_height = evaluate(tools, session, "document.documentElement.scrollHeight")
        tools.call("Emulation.setDeviceMetricsOverride",
                   {"width": VIEWPORT[0], "height": min(int(page_height), MAX_VIEWPORT_HEIGHT),
                    "deviceScaleFactor": 1, "mobile": False}, session)
        layout = evaluate(tools, session, LAYOUT_SCRIPT)
        if expect_sections is not None and len(layout) != expect_sections:
            failures.append("%d sections, expected %d" % (len(layout), expect_sections))
        figures = 0
        for section in layout:
            for f in section["figures"]:
                figures += 1
                where = "%s %s(%s)" % (section["id"], f["plot"], f["key"])
                if not f["drawn"]:
                    failures.append(where + ": not drawn")
                if not f["canvases"]:
                    failures.append(where + ": no canvas")
                for k, share in enumerate(f["canvases"]):
                    if share < MIN_CANVAS_INK:
                        failures.append("%s: canvas %d is blank (%.4f drawn)" % (where, k, share))
            beyond = section["y"] + section["height"] > MAX_VIEWPORT_HEIGHT
            shot = tools.call("Page.captureScreenshot", {
                "format": "png", "captureBeyondViewport": beyond,
                "clip": {"x": section["x"], "y": section["y"], "width": section["width"],
                         "height": section["height"], "scale": CHECK_SCALE}}, session)
            png = base64.b64decode(shot["data"])
            share, colours = ink(png)
            print("  %-16s %-13s %5.0f px tall, %2d figures, %4.1f %% ink, %3d colours" % (
                section["id"], section["kind"], section["height"], len(section["figures"]),
                100 * share, colours))
            if share < MIN_INK_FRACTION or colours < MIN_COLOURS:
                failures.append("%s: the screenshot is blank (%.3f ink, %d colours)" % (
                    section["id"], share, colours))
            if screenshots:
                full = tools.call("Page.captureScreenshot", {
                    "format": "png", "captureBeyondViewport": beyond,
                    "clip": {"x": section["x"], "y": section["y"], "width": section["width"],
                             "height": section["height"], "scale": 1}}, session)
                with open(os.path.join(screenshots, section["id"] + ".png"), "wb") as f:
                    f.write(base64.b64decode(full["data"]))

        for e in tools.events:
            method, params = e.get("method"), e.get("params", {})
            if method == "Runtime.exceptionThrown":
                failures.append("script exception: %s" % params["exceptionDetails"].get(
                    "exception", {}).get("description", params["exceptionDetails"].get("text")))
            elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                failures.append("console error: %s" % [a.get("value", a.get("description"))
                                                       for a in params.get("args", [])])
            elif method == "Log.entryAdded" and params["entry"]["level"] == "error":
                failures.append("browser error: %s" % params["entry"]["text"])
            elif method == "Network.requestWillBeSent":
                req = params["request"]["url"]
                if not (req.startswith("data:") or req == url):
                    failures.append("the page requested %s (it must need nothing else)" % req)
        print("rendered %s in %.2f s: %d sections, %d figures" % (
            report, render_s, len(layout), figures))
    finally:
        tools.close()
        shutil.rmtree(user_data, ignore_errors=True)
    for f in failures:
        print("FAIL: " + f)
    return 1 if failures else 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report")
    parser.add_argument("--screenshots", help="also save each section's screenshot here")
    parser.add_argument("--expect-sections", type=int)
    args = parser.parse_args()
    if args.screenshots:
        os.makedirs(args.screenshots, exist_ok=True)
    return check(args.report, args.screenshots, args.expect_sections)


if __name__ == "__main__":
    sys.exit(main())
