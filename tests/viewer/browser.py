"""Headless Chromium (Debian's, through playwright's executable_path) on a viewer page."""
from __future__ import annotations

import io
import re
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

# FACTS.md: SwiftShader WebGL in headless Chromium, and nothing reaching out
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--no-first-run"]
VIEWPORT = {"width": 1280, "height": 860}
DOCS_VIEWPORT = {"width": 1400, "height": 1300}
SCREENSHOT_TIMEOUT_MS = 120_000   # SwiftShader on a busy 2-core machine
SCREENSHOT_DIR = Path(__file__).resolve().parents[2] / "out" / "viewer-screenshots"


@contextmanager
def browser(executable: str) -> Iterator[object]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=executable, args=CHROMIUM_FLAGS, headless=True)
        try:
            yield b
        finally:
            b.close()


LOCAL = re.compile(r"^(data:|blob:|(https?|wss?)://(127\.0\.0\.1|localhost)(:\d+)?(/|$))")


def open_viewer(b, url: str, external: list[str] | None = None):
    """A page on the viewer; requests to anything but this machine (loopback) are recorded in `external`."""
    page = b.new_page(viewport=VIEWPORT)
    if external is not None:
        page.on("request", lambda r: None if LOCAL.match(r.url) else external.append(r.url))
    page.goto(url)
    page.wait_for_selector("canvas", timeout=60_000)
    return page


def wait_for(predicate: Callable[[], object], timeout: float = 60.0, what: str = "condition") -> object:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.25)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def active_state(page) -> str | None:
    """The state-machine panel's active state, as the page shows it."""
    text = page.inner_text("body")
    m = re.search(r"Active state:\s*(\S+)", text)
    return m.group(1) if m else None


def sim_time(page) -> float | None:
    m = re.search(r"t = (-?[\d.]+) s", page.inner_text("body"))
    return float(m.group(1)) if m else None


def canvas_pixels(page, path: Path | None = None) -> np.ndarray:
    """The 3D canvas as an RGB array (optionally saved as PNG)."""
    from PIL import Image

    png = page.locator("canvas").first.screenshot(timeout=SCREENSHOT_TIMEOUT_MS)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def save_page(page, name: str) -> Path:
    """A screenshot for people: the software-WebGL notice dismissed, tall enough to show the force plot."""
    path = SCREENSHOT_DIR / name
    path.parent.mkdir(parents=True, exist_ok=True)
    close = page.locator(".mantine-Notification-closeButton")
    if close.count():
        close.first.click()
    size = page.viewport_size
    page.set_viewport_size(DOCS_VIEWPORT)
    time.sleep(1.5)  # the canvas re-renders at the new size
    try:
        page.screenshot(path=str(path), timeout=SCREENSHOT_TIMEOUT_MS)
    finally:
        page.set_viewport_size(size)
    return path


def scrub_to(page, fraction: float) -> None:
    """Click the playback slider's track at `fraction` of its length, as a user would."""
    track = page.locator(".mantine-Slider-root").first
    box = track.bounding_box()
    page.mouse.click(box["x"] + fraction * box["width"], box["y"] + box["height"] / 2)


def orange_fraction(pixels: np.ndarray) -> float:
    """Share of the canvas in the robot links' orange (skills/viewer/robot_geometry.py ORANGE, shaded)."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return float(np.mean((r > 150) & (g > 50) & (g < 170) & (b < 80) & (r - g > 70)))
