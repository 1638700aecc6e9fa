"""Test helper: open a local page in headless Chromium over the DevTools protocol and report what loaded.

Only the loopback address is used (Chromium's debugging port on 127.0.0.1); the page is a file:// URL.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from base64 import b64decode
from pathlib import Path
from typing import Any

from websockets.sync.client import connect

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--autoplay-policy=no-user-gesture-required", "--remote-debugging-address=127.0.0.1",
         "--remote-debugging-port=0")
# Cells that hold no value (as the report page writes them).
EMPTY_CELLS = ("", "-", "n/a")
# Evaluated in the page: the state of every table (rows, headers with their tooltips, columns without any value,
# width against its section), the legend's terms, the hints, every image and video, and whether the page is wider
# than the window.
_CHECK = """JSON.stringify({
  tables: [...document.querySelectorAll('table')].map(t => t.rows.length),
  headers: [...document.querySelectorAll('table')].map(t => [...t.tHead.rows[0].cells].map(
    c => ({text: c.textContent, title: c.getAttribute('title')}))),
  empty_columns: [...document.querySelectorAll('table')].map(t => [...t.tHead.rows[0].cells].map((c, j) => j).filter(
    j => j > 0 && [...t.tBodies[0].rows].every(r => EMPTY.includes(r.cells[j].textContent.trim())))),
  overflow: [...document.querySelectorAll('table')].map(t => t.getBoundingClientRect().width
    - t.parentElement.getBoundingClientRect().width),
  legend: [...document.querySelectorAll('dl.legend dt')].map(d => d.textContent),
  hints: [...document.querySelectorAll('ul.hints li')].map(li => li.textContent),
  page_overflow: document.documentElement.scrollWidth - document.documentElement.clientWidth,
  images: [...document.images].map(i => ({src: i.getAttribute('src'), ok: i.complete && i.naturalWidth > 0})),
  videos: [...document.querySelectorAll('video')].map(v => ({src: v.getAttribute('src'), ready: v.readyState,
                                                              error: v.error ? v.error.code : null,
                                                              width: v.videoWidth})),
  height: document.documentElement.scrollHeight})"""


def chromium() -> str | None:
    """The Chromium binary, if installed."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


class _Page:
    def __init__(self, url: str) -> None:
        self.ws = connect(url, max_size=None, open_timeout=30)
        self.next_id = 0
        self.events: list[dict[str, Any]] = []

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv(timeout=30))
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def wait_for(self, event: str, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not any(e.get("method") == event for e in self.events):
            self.events.append(json.loads(self.ws.recv(timeout=max(0.1, deadline - time.monotonic()))))

    def evaluate(self, expression: str) -> Any:
        return json.loads(self.call("Runtime.evaluate", expression=expression, returnByValue=True)["result"]["value"])


def inspect_page(page: Path, screenshot: Path, width: int = 1200, settle_s: float = 10.0) -> dict[str, Any]:
    """Load ``page``; return its tables, images, videos and console errors; save a full-page PNG screenshot."""
    if not page.is_file():
        raise FileNotFoundError(f"{page}: no such page")
    binary = chromium()
    if binary is None:
        raise RuntimeError("chromium is not installed")
    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        proc = subprocess.Popen([binary, *FLAGS, f"--user-data-dir={profile}", "about:blank"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
        try:
            port = None
            while port is None:
                line = proc.stderr.readline()
                if not line:
                    raise RuntimeError("chromium exited before opening its debugging port")
                match = re.search(r"ws://127\.0\.0\.1:(\d+)/", line)
                port = match and int(match.group(1))
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=30) as response:
                target = next(t for t in json.load(response) if t["type"] == "page")
            tab = _Page(target["webSocketDebuggerUrl"])
            for domain in ("Page", "Runtime", "Log"):
                tab.call(f"{domain}.enable")
            tab.call("Emulation.setDeviceMetricsOverride", width=width, height=900, deviceScaleFactor=1, mobile=False)
            tab.call("Page.navigate", url=page.resolve().as_uri())
            tab.wait_for("Page.loadEventFired", timeout=30)
            deadline = time.monotonic() + settle_s
            check = _CHECK.replace("EMPTY", json.dumps(EMPTY_CELLS))
            state = tab.evaluate(check)
            while any(v["ready"] < 2 and v["error"] is None for v in state["videos"]) and time.monotonic() < deadline:
                time.sleep(0.2)
                state = tab.evaluate(check)
            tab.call("Emulation.setDeviceMetricsOverride", width=width, height=min(int(state["height"]), 8000),
                     deviceScaleFactor=1, mobile=False)
            shot = tab.call("Page.captureScreenshot", format="png")
            screenshot.write_bytes(b64decode(shot["data"]))
            state["console_errors"] = [
                e["params"] for e in tab.events
                if e.get("method") == "Runtime.exceptionThrown"
                or (e.get("method") == "Runtime.consoleAPICalled" and e["params"].get("type") == "error")
                or (e.get("method") == "Log.entryAdded" and e["params"]["entry"].get("level") == "error")]
            tab.ws.close()
            return state
        finally:
            os.killpg(proc.pid, signal.SIGKILL)  # the browser and its helper processes
            proc.wait()


def check_report_page(page: Path, screenshot: Path, images: list[str], videos: list[str] = ()) -> dict[str, Any]:
    """Open a run's report.html: every table, image and video must load, with no console error, and the page
    must explain itself: every column header has a tooltip and a legend entry, no column is empty in every row,
    and no table is wider than its section (nor the page than the window).

    In CI (``CI=true``) a missing Chromium fails; elsewhere the calling test is skipped.
    """
    import pytest

    if chromium() is None:
        if os.environ.get("CI") == "true":
            pytest.fail("chromium is required in CI (.ci/run installs Debian's package)")
        pytest.skip("chromium not installed (apt-get install chromium)")
    state = inspect_page(page, screenshot)
    assert state["console_errors"] == []
    assert state["tables"] and all(rows >= 2 for rows in state["tables"])
    explained = {term for entry in state["legend"] for term in entry.split(", ")}
    for headers in state["headers"]:
        assert all(h["title"] for h in headers), [h["text"] for h in headers if not h["title"]]
        assert {h["text"] for h in headers} <= explained, {h["text"] for h in headers} - explained
    assert state["empty_columns"] == [[] for _ in state["tables"]], state["empty_columns"]
    assert all(excess <= 0.5 for excess in state["overflow"]), state["overflow"]
    assert state["page_overflow"] <= 0, state["page_overflow"]
    assert sorted(i["src"] for i in state["images"]) == sorted(images)
    assert all(i["ok"] for i in state["images"]), state["images"]
    assert sorted(v["src"] for v in state["videos"]) == sorted(videos)
    assert all(v["error"] is None and v["ready"] >= 2 and v["width"] > 0 for v in state["videos"]), state["videos"]
    return state
