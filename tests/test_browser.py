"""The real-browser check of a recording (verification/browser/check_viewer.py): its pixel analysis on
synthetic pictures (default run), and the whole check in headless Chromium (marker `browser`)."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from verification.browser import check_viewer as cv

ROOT = Path(__file__).resolve().parents[1]


def picture(upside_down=False):
    """A viewer-like picture: white background, a frame of brown wall dummies, grey gas, a blue drop on
    the floor (or hanging from the ceiling), small shaded variations as the viewer draws them."""
    rng = np.random.default_rng(0)
    img = np.full((300, 400, 3), 255, np.uint8)
    img[40:260, 20:380] = (190, 110, 35)                                       # walls (3 layers thick)
    img[70:230, 50:350] = (150, 150, 150)                                      # gas
    img[180:230, 150:250] = (30, 100, 230)                                     # the drop on the floor
    img[230:240, 150:250] = (100, 185, 255)                                    # liquid-typed dummies
    img[60:70, 100:300] = 255                                                  # gaps between layers
    shade = rng.uniform(0.8, 1.0, img.shape[:2])[..., None]
    img = np.where((img == 255).all(axis=2, keepdims=True), img, (img * shade).astype(np.uint8))
    return img[::-1].copy() if upside_down else img


def test_pixel_check_passes_right_side_up_and_fails_otherwise():
    res = cv.analyse(picture())
    assert res["ok"], cv.report(res)
    lh = res["lower_half"]
    assert lh["liquid_median_row"] > lh["gas_median_row"]
    flipped = cv.analyse(picture(upside_down=True))
    assert not flipped["ok"] and any("upside down" in p or "ceiling" in p for p in flipped["problems"])
    blank = cv.analyse(np.full((300, 400, 3), 255, np.uint8))
    assert not blank["ok"] and any(p.startswith("blank") for p in blank["problems"])
    no_gas = picture()
    no_gas[(no_gas == no_gas[100, 100]).all(axis=2)] = 255
    no_gas[70:180, 50:350] = 255
    assert not cv.analyse(no_gas)["ok"]
    # the typed-liquid dummies' light blue is not counted as liquid
    m = cv.classify(picture())
    assert not m["liquid"][232:238].any() and m["liquid"][190:220, 160:240].all()


def _browser_missing():
    if not Path(cv.CHROMIUM).exists():
        return f"no Chromium at {cv.CHROMIUM}"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is not installed"
    return None


@pytest.mark.browser
def test_recording_in_headless_chromium_is_right_side_up(tmp_path):
    why = _browser_missing()
    if why:
        pytest.skip(why)
    shot = tmp_path / "viewer.png"
    p = subprocess.run([sys.executable, str(ROOT / "verification/browser/check_viewer.py"), "--out", str(shot),
                        "--small", str(tmp_path / "small.png")], cwd=ROOT, capture_output=True, text=True,
                       timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)})
    print(p.stdout, p.stderr)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "pixel check passed" in p.stdout and "%2Frelay" in p.stdout          # the address rerun 0.47 serves
    assert shot.stat().st_size > 10_000 and (tmp_path / "small.png").stat().st_size < 300_000
