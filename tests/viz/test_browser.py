"""Real-browser check: headless Chromium renders the offline HTML and the animation plays.

Chromium renders WebGL through SwiftShader (``--enable-unsafe-swiftshader``; the flag
``--use-gl=swiftshader`` does not work headless).
CI's ``.ci/run`` installs Debian's chromium; the test skips, saying so, only where
no chromium executable exists.
"""

import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from nsmb.viz.cli import replay

pytestmark = pytest.mark.browser

CHROMIUM = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome")
                 if shutil.which(n)), None)


def screenshot(html: Path, png: Path, virtual_ms: int, size=(640, 480)) -> np.ndarray:
    """Render ``html`` headless after ``virtual_ms`` of virtual time; the RGB pixels."""
    with tempfile.TemporaryDirectory() as profile:
        cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
               "--enable-unsafe-swiftshader", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--no-first-run",
               f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
               f"--virtual-time-budget={virtual_ms}", f"--screenshot={png}",
               html.resolve().as_uri()]
        subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    assert png.is_file(), f"chromium wrote no screenshot for {html}"
    with Image.open(png) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int16)


def _ball_pixels(img: np.ndarray) -> np.ndarray:
    """Pixels of the orange ball (0xE07020, Lambert-shaded)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 150) & (g > 50) & (g < 150) & (b < 80) & (r - b > 120)


@pytest.mark.skipif(CHROMIUM is None, reason="no chromium executable: install Debian's "
                    "`chromium` (CI's .ci/run does) to run the real-browser replay test")
def test_headless_chromium_renders_the_replay_and_it_plays(ball_dir, tmp_path):
    html = tmp_path / "ball.html"
    replay(ball_dir, html=html, fps=30, speed=0.25)  # 1 s of falling and bouncing in 4 s
    early = screenshot(html, tmp_path / "early.png", 500)
    late = screenshot(html, tmp_path / "late.png", 3500)
    for img in (early, late):
        assert img.std() > 5, "blank screenshot"
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20, "no shading: WebGL did not draw"
        assert _ball_pixels(img).sum() > 200, "the ball is not in the picture"
    assert np.abs(early - late).sum() > 0
    ys = [np.nonzero(_ball_pixels(img))[0].mean() for img in (early, late)]
    assert abs(ys[0] - ys[1]) > 5, f"the ball did not move between the frames (rows {ys})"


def _master_pixels(img: np.ndarray) -> np.ndarray:
    """Pixels of the blue master carriage / channel arrow (0x3070C0, shaded)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (b > 140) & (r < 100) & (g > 70) & (g < 170) & (b - r > 80)


@pytest.mark.skipif(CHROMIUM is None, reason="no chromium executable: install Debian's "
                    "`chromium` (CI's .ci/run does) to run the real-browser replay test")
def test_headless_chromium_plays_the_teleop_schematic(tmp_path):
    """The schematic of a study without bodies renders and its master carriage moves."""
    from nsmb.studies import run_scene

    d = run_scene("teleop-robots", {"part": "compare", "cycles": 1}).write_dir(tmp_path / "tr")
    html = tmp_path / "tr.html"
    replay(d, html=html, fps=15)  # App. G stroke out (0-3 s) and back (3-6 s)
    early = screenshot(html, tmp_path / "early.png", 500)
    late = screenshot(html, tmp_path / "late.png", 2500)
    for img in (early, late):
        assert img.std() > 5, "blank screenshot"
        assert _master_pixels(img).sum() > 100, "the master carriage is not in the picture"
    moved = _master_pixels(early) ^ _master_pixels(late)  # the channel arrow does not move
    assert moved.sum() > 50, "the master carriage did not move between the frames"
