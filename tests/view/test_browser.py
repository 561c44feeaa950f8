"""The view in a real browser: headless Chromium (Debian's package, driven by Playwright)
opens a replayed trial; the page connects, the scene holds the expected objects, and a
screenshot is saved (into the test's folder; also to $HEFTKIT_VIEW_SCREENSHOT when set,
which is how docs/figures/view.png is made)."""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser", reason="the view is the optional [view] extra")
playwright = pytest.importorskip("playwright.sync_api", reason="playwright is in the test extra")

from heftkit.view.replay import load_trial  # noqa: E402
from heftkit.view.server import NODES, ViewServer  # noqa: E402
from heftkit.view.surface import MIN_VIEW_CONTACTS  # noqa: E402

#: Where Debian's packages put Chromium (chromium-headless-shell first); $HEFTKIT_CHROMIUM wins.
CHROMIUM_CANDIDATES = (
    "/usr/bin/chromium-headless-shell",
    "/usr/lib/chromium/chromium-headless-shell",
    "/usr/bin/chromium",
    "/usr/lib/chromium/chromium",
)
LAUNCH_ARGS = [
    "--no-sandbox",
    "--headless",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
#: Seconds to wait for the page to connect and draw (software rendering on 2 cores).
PAGE_TIMEOUT_S = 60.0


def _chromium() -> str | None:
    own = os.environ.get("HEFTKIT_CHROMIUM")
    if own:
        return own
    for path in CHROMIUM_CANDIDATES:
        if os.path.exists(path):
            return path
    return shutil.which("chromium-headless-shell") or shutil.which("chromium")


@pytest.mark.slow
def test_a_replayed_trial_in_headless_chromium(tmp_path: Path, trial_dir: Path) -> None:
    exe = _chromium()
    if exe is None:
        pytest.skip(
            "no Chromium binary (apt-get install chromium-headless-shell; .ci/run does); "
            f"looked for {', '.join(CHROMIUM_CANDIDATES)} and $HEFTKIT_CHROMIUM"
        )
    replay = load_trial(trial_dir)
    server = ViewServer(port=0, title="heftkit view")
    try:
        server.set_timeline(replay.frames)
        server.seek(len(replay.frames) - 1)  # the end of the trial: every touch, the estimate
        expected = {NODES[k] for k in ("true_mesh", "contacts", "normals", "free", "com",
                                       "com_1sigma", "com_3sigma", "gravity", "ee1", "ee2",
                                       "wrench_ee1", "wrench_ee2")}  # fmt: skip
        if len(replay.frames[-1].contacts_m) >= MIN_VIEW_CONTACTS:
            expected.add(NODES["gpis"])
        assert expected <= set(server.nodes())
        shot = tmp_path / "view.png"
        with playwright.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=exe, args=LAUNCH_ARGS)
            try:
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                page.goto(server.url, timeout=PAGE_TIMEOUT_S * 1000)
                page.wait_for_selector("canvas", timeout=PAGE_TIMEOUT_S * 1000)
                deadline = time.monotonic() + PAGE_TIMEOUT_S
                while server.n_clients < 1 and time.monotonic() < deadline:
                    time.sleep(0.1)
                assert server.n_clients == 1  # the page's websocket reached the server
                page.get_by_text(replay.frames[-1].caption).wait_for(
                    timeout=PAGE_TIMEOUT_S * 1000
                )  # the side panel shows the frame's caption
                page.get_by_text("play / pause").wait_for()
                page.wait_for_timeout(2000)  # let the scene render
                page.screenshot(path=str(shot))
            finally:
                browser.close()
        from PIL import Image

        pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
        assert pixels.shape == (800, 1280) and pixels.std() > 1.0  # not a blank page
        target = os.environ.get("HEFTKIT_VIEW_SCREENSHOT")
        if target:
            shutil.copyfile(shot, target)
    finally:
        server.close()
