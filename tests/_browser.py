"""Headless Chromium screenshots for the browser tests, and PNG pixel helpers.

Chromium runs with a fresh profile and with every background network feature off, so a test
loads only the page it names (a local file or a server on 127.0.0.1).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

ENABLE_HINT = (
    "headless Chromium is not installed: install it with `apt-get update && apt-get install -y chromium` "
    "(Debian/Ubuntu, as root) "
    "to run the browser tests"
)
CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-default-apps",
    "--disable-extensions",
    "--hide-scrollbars",
)


def chromium() -> str:
    """Path of a Chromium executable; skips the test (fails it under CI) when there is none."""
    for name in CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    if os.environ.get("CI"):
        pytest.fail(ENABLE_HINT)
    pytest.skip(ENABLE_HINT)


def screenshot(url: str, png: Path, *, size: tuple[int, int] = (800, 600), budget_ms: int = 3000,
               timeout: float = 45.0) -> np.ndarray:
    """Load ``url`` in headless Chromium, save a screenshot to ``png`` and return its pixels.

    Chromium sometimes writes the screenshot and then does not exit while a page keeps animating;
    the screenshot counts once Chromium reports it written, and the browser (its own process group)
    is then ended.

    Returns:
        ``(height, width, 3)`` RGB floats in [0, 1].
    """
    exe = chromium()
    png = Path(png)
    png.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        log_path = Path(profile) / "chromium.log"
        args = [exe, *FLAGS, f"--user-data-dir={profile}/data", f"--window-size={size[0]},{size[1]}",
                f"--screenshot={png}", f"--virtual-time-budget={budget_ms}", url]
        with open(log_path, "wb") as log:
            proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    start_new_session=True)
        try:
            deadline = time.monotonic() + timeout
            written_at = None
            while proc.poll() is None and time.monotonic() < deadline:
                if written_at is None and "bytes written to file" in log_path.read_text(errors="replace"):
                    written_at = time.monotonic()
                if written_at is not None and time.monotonic() - written_at > 3.0:
                    break  # written, but the browser lingers
                time.sleep(0.05)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(10)
        log_text = log_path.read_text(errors="replace")
    if not png.exists():
        raise AssertionError(f"Chromium wrote no screenshot of {url}; its output ends:\n{log_text[-2000:]}")
    return read_png(png)


def read_png(path: Path) -> np.ndarray:
    """``(h, w, 3)`` RGB floats in [0, 1] of a PNG (Pillow)."""
    from PIL import Image

    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=float) / 255.0


def colour_mask(pixels: np.ndarray, rgb: tuple[float, float, float], tol: float = 0.12) -> np.ndarray:
    """Pixels within ``tol`` (per channel, after normalising brightness) of the colour ``rgb``."""
    target = np.asarray(rgb, dtype=float)
    # shading scales a lit colour: compare chromaticity (colour / its brightest channel) and
    # require a plausible brightness
    peak = pixels.max(axis=-1, keepdims=True)
    chroma = pixels / np.maximum(peak, 1e-6)
    want = target / target.max()
    close = np.all(np.abs(chroma - want) <= tol, axis=-1)
    return close & (peak[..., 0] > 0.25 * target.max()) & (peak[..., 0] < min(1.0, 1.6 * target.max()) + 1e-9)


def centroid(mask: np.ndarray) -> np.ndarray:
    """``(row, column)`` of the mask's pixels [px]."""
    rows, cols = np.nonzero(mask)
    return np.array([rows.mean(), cols.mean()])
