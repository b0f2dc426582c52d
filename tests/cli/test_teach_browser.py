"""``sptoolbox teach`` in a real browser: headless Chromium moves a slider and the gain and the figure change.

Marker ``browser``. Needs Chromium (Debian's ``chromium``; ``.ci/run`` installs it when missing), playwright (the
test extra; it drives the system Chromium, no browser download) and marimo (the test and teach extras). Where one
is missing the test skips and says which, except when ``SPTOOLBOX_REQUIRE_BROWSER=1`` (set by ``.ci/run``): then a
missing piece fails it, so CI cannot pass without having run it.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[2]
# What the probe of this machine found necessary: without the background-networking flags Chromium keeps trying
# to reach Google's hosts, which a closed network refuses.
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _chromium() -> str | None:
    for name in (os.environ.get("SPTOOLBOX_CHROMIUM", ""), "chromium", "chromium-browser", "google-chrome"):
        if name and (path := shutil.which(name)):
            return path
    return None


def _require(what: str, ok: bool) -> None:
    if ok:
        return
    if os.environ.get("SPTOOLBOX_REQUIRE_BROWSER", "").strip() not in ("", "0"):
        pytest.fail(f"the browser test needs {what} (SPTOOLBOX_REQUIRE_BROWSER is set)")
    pytest.skip(f"the browser test needs {what}")


@contextlib.contextmanager
def _served(notebook: str):
    """``sptoolbox teach NOTEBOOK --port 0 --no-browser`` running; yields its URL."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "sptoolbox", "teach", notebook, "--port", "0", "--no-browser"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                            start_new_session=True)
    try:
        first = proc.stdout.readline()
        match = re.search(r"http://[\w.\-]+:\d+", first)
        assert match, f"no URL in the first line of sptoolbox teach: {first!r}"
        url = match.group(0)
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(url, timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            assert proc.poll() is None, f"sptoolbox teach exited with {proc.returncode}: {proc.stdout.read()}"
            assert time.monotonic() < deadline, "sptoolbox teach did not answer within 60 s"
            time.sleep(0.3)
        yield url
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def _state(page) -> tuple[str, str]:
    """(the gain paragraph's text, the figure's image source)."""
    text = page.get_by_text("||K - Kbar||").first.inner_text()
    return text, page.locator("img").first.get_attribute("src")


def _wait_for(page, done, what: str, timeout: float = 60.0) -> tuple[str, str]:
    """The page's state once ``done(state)`` holds (the app recomputes after each key press)."""
    deadline = time.monotonic() + timeout
    now = ("", "")
    while time.monotonic() < deadline:
        with contextlib.suppress(Exception):
            now = _state(page)
            if done(now):
                return now
        time.sleep(0.25)
    raise AssertionError(f"the page did not show {what} within {timeout:.0f} s: still {now[0]!r}")


def test_moving_the_band_slider_changes_the_gain_and_the_figure(tmp_path):
    chromium = _chromium()
    _require("Chromium (apt-get install chromium)", chromium is not None)
    _require("playwright (pip install playwright)", importlib.util.find_spec("playwright") is not None)
    _require("marimo (pip install 'sptoolbox[teach]')", importlib.util.find_spec("marimo") is not None)
    from playwright.sync_api import sync_playwright

    with _served("algorithm1") as url, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 1300, "height": 1300})
            page.goto(url)
            page.wait_for_selector("text=||K - Kbar||", timeout=90_000)
            before = _state(page)
            assert before[0].startswith("accurate"), before[0]  # the defaults learn Kbar (the atlas's default cell)
            assert before[1].startswith("data:image/png")
            sliders = page.locator("[role=slider]")
            assert sliders.count() == 4  # eps, band top, record length, seed
            band = sliders.nth(1)
            assert band.get_attribute("aria-valuenow") == "2"  # step 2 of the list: the default band top 2.325 rad/s
            band.focus()
            for _ in range(4):  # 2.325 -> 50 rad/s: the exploration reaches towards the fast modes (46.5 rad/s)
                page.keyboard.press("ArrowRight")
            after = _wait_for(page, lambda st: "to 50 rad/s" in st[0], "the band 5 to 50 rad/s")
            assert band.get_attribute("aria-valuenow") == "6"
            assert after[1] != before[1]  # a new figure
            assert after[0].split()[0] in ("biased", "destabilizing", "not_converged"), after[0]
            rel = [float(x) for x in re.findall(r"\|\|K - Kbar\|\| / \|\|Kbar\|\| = ([\d.]+)%", after[0])]
            assert rel and rel[0] > 1.0, after[0]  # more than 1 % off, against 0.11 % at the default band
            shot = tmp_path / "teach_algorithm1.png"
            page.screenshot(path=str(shot), full_page=True)
            assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20_000
            print(f"screenshot: {shot}")
        finally:
            browser.close()
