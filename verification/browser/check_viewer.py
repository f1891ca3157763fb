"""Real-browser check of a run's recording: record a short run (or take a given .rrd), serve it with
`refsph replay --web`, load the web viewer in headless Chromium through Playwright, wait until the picture
stops changing, save a screenshot, and check from its pixels that

  * the particles view is not blank: liquid (blue), gas (grey) and wall-dummy (brown) pixels are all there;
  * the scene is right side up: in the lower half of the box, over the drop's columns, the liquid's colour
    lies below the gas's, and the drop is nearer the floor than the ceiling.

    PYTHONPATH=. python verification/browser/check_viewer.py [--rrd RUN.rrd] [--out shot.png] [--small docs.png]

Needs the Python package playwright and a Chromium (default /usr/bin/chromium, Debian's package chromium;
Playwright's own browser download is not used).  Exit status 0: the pixel check passed; 1: it failed; 2: the
viewer could not be loaded.  The pixel analysis (`analyse`) works on any RGB array, so tests can feed it
synthetic or flipped pictures.
"""
from __future__ import annotations

import argparse
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
VIEWPORT = {"width": 1400, "height": 800}


# --- pixels -------------------------------------------------------------------------------------------
def classify(img: np.ndarray) -> dict:
    """Boolean masks of the recording's three particle colours (refsph.recording.CLASSES) in an RGB image.
    The viewer shades each disk, so the tests are on hue and chroma, not exact values."""
    a = np.asarray(img)[..., :3].astype(np.int16)
    r, g, b = a[..., 0], a[..., 1], a[..., 2]
    hi, lo = a.max(axis=2), a.min(axis=2)
    liquid = (b > 140) & (b - r > 110) & (g < 0.6 * b) & (r < 110)   # (30, 100, 230) shaded, not (100, 185, 255)
    gas = (hi - lo < 14) & (lo > 90) & (hi < 215)                           # (150, 150, 150) shaded
    wall = (r > 110) & (r - b > 70) & (r > g + 25)                           # (190, 110, 35) shaded
    return dict(liquid=liquid, gas=gas, wall=wall)


def _bands(count: np.ndarray, frac: float = 0.5):
    """First and last index where `count` exceeds `frac` of its maximum (None if empty)."""
    if count.max(initial=0) == 0:
        return None
    idx = np.flatnonzero(count > frac * count.max())
    return int(idx[0]), int(idx[-1])


def analyse(img: np.ndarray, min_pixels: int = 400) -> dict:
    """Pixel check of a viewer screenshot (or any RGB array).  The box is found from the wall-dummy frame:
    its floor and ceiling are the rows, its side walls the columns, crowded with wall pixels.  Returns a dict
    with the counts, the box, the rows compared, the failures (`problems`) and `ok`."""
    m = classify(img)
    counts = {k: int(v.sum()) for k, v in m.items()}
    out = dict(counts=counts, problems=[])
    for k, n in counts.items():
        if n < min_pixels:
            out["problems"].append(f"blank: only {n} {k} pixels (at least {min_pixels})")
    rows, cols = _bands(m["wall"].sum(axis=1)), _bands(m["wall"].sum(axis=0))
    if out["problems"] or rows is None or cols is None:
        out["problems"].append("no box of wall dummies found" if rows is None or cols is None else "")
        out["problems"] = [p for p in out["problems"] if p]
        out["ok"] = False
        return out
    top, bottom = rows
    left, right = cols
    out["box"] = dict(top=top, bottom=bottom, left=left, right=right)
    inner = np.zeros(m["wall"].shape, bool)
    inner[top:bottom + 1, left:right + 1] = True
    liq, gas = m["liquid"] & inner, m["gas"] & inner
    mid = (top + bottom) // 2
    lower = np.zeros_like(inner)
    lower[mid:bottom + 1] = True
    lr, lc = np.nonzero(liq)
    if len(lr) < min_pixels:
        out["problems"].append(f"only {len(lr)} liquid pixels inside the box")
        out["ok"] = False
        return out
    # the drop's columns: the middle half of the liquid's horizontal extent
    c0, c1 = np.percentile(lc, [25, 75]).astype(int)
    cols_mask = np.zeros_like(inner)
    cols_mask[:, c0:c1 + 1] = True
    lrow = np.nonzero(liq & lower & cols_mask)[0]
    grow = np.nonzero(gas & lower & cols_mask)[0]
    out["lower_half"] = dict(rows=[mid, bottom], columns=[int(c0), int(c1)], liquid_pixels=len(lrow),
                             gas_pixels=len(grow))
    if len(lrow) < min_pixels // 4:
        out["problems"].append(f"only {len(lrow)} liquid pixels in the lower half of the box over the drop "
                               f"(upside down?)")
    elif len(grow) < min_pixels // 4:
        out["problems"].append(f"only {len(grow)} gas pixels in the lower half of the box over the drop")
    else:
        lmed, gmed = float(np.median(lrow)), float(np.median(grow))
        out["lower_half"].update(liquid_median_row=lmed, gas_median_row=gmed)
        if not lmed > gmed:                               # screen rows grow downwards
            out["problems"].append(f"liquid (median row {lmed:.0f}) not below the gas (median row {gmed:.0f}) in "
                                   f"the lower half of the box")
    gap_floor, gap_ceiling = bottom - int(lr.max()), int(lr.min()) - top
    out["drop_gaps_px"] = dict(floor=gap_floor, ceiling=gap_ceiling)
    if not gap_floor < gap_ceiling:
        out["problems"].append(f"the drop is nearer the ceiling ({gap_ceiling} px) than the floor ({gap_floor} px)")
    out["ok"] = not out["problems"]
    return out


def report(res: dict) -> str:
    c = res["counts"]
    s = f"pixels: liquid {c['liquid']}, gas {c['gas']}, wall {c['wall']}"
    if "box" in res:
        b = res["box"]
        s += f"; box rows {b['top']}-{b['bottom']}, columns {b['left']}-{b['right']}"
    lh = res.get("lower_half", {})
    if "liquid_median_row" in lh:
        s += (f"; lower half over the drop (columns {lh['columns'][0]}-{lh['columns'][1]}): liquid median row "
              f"{lh['liquid_median_row']:.0f} below gas median row {lh['gas_median_row']:.0f}"
              if res["ok"] else f"; liquid median row {lh['liquid_median_row']:.0f}, gas {lh['gas_median_row']:.0f}")
    if "drop_gaps_px" in res:
        g = res["drop_gaps_px"]
        s += f"; drop {g['floor']} px above the floor, {g['ceiling']} px below the ceiling"
    return s + ("\npixel check passed" if res["ok"] else "\npixel check FAILED: " + "; ".join(res["problems"]))


# --- browser ------------------------------------------------------------------------------------------
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def record_short_run(out_dir: Path) -> Path:
    """A 300-step sessile run, fields every 50 steps (a few seconds)."""
    cmd = [sys.executable, "-m", "refsph.cli", "run", "sessile", "--steps", "300", "--log-every", "50",
           "--out", str(out_dir), "--quiet"]
    subprocess.run(cmd, check=True)
    return out_dir / "run.rrd"


def _wait_http(url: str, timeout: float):
    t0 = time.time()
    while time.time() - t0 < timeout:
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            time.sleep(0.3)
    raise TimeoutError(f"{url}: no answer within {timeout:g} s")


def screenshot(rrd: Path, out: Path, timeout: float = 240.0, chromium: str = CHROMIUM, settle: int = 2,
               log=print) -> np.ndarray:
    """Serve `rrd` with `refsph replay --web`, load the printed address in headless Chromium, wait until the
    particle pixels (`classify`) of `settle` consecutive screenshots 3 s apart are the same and not blank
    (all data shown; the viewer's latency read-out may still change), save the last to `out`."""
    from playwright.sync_api import sync_playwright
    web, grpc = free_port(), free_port()
    cmd = [sys.executable, "-m", "refsph.cli", "replay", str(rrd), "--web", "--web-port", str(web),
           "--grpc-port", str(grpc)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        line = proc.stdout.readline().strip()
        log(f"refsph replay: {line}")
        if "open " not in line:
            raise RuntimeError(f"refsph replay printed no address: {line!r}")
        url = line.split("open ", 1)[1].split()[0]
        _wait_http(f"http://127.0.0.1:{web}/", 30)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium, headless=True, args=CHROMIUM_FLAGS)
            try:
                page = browser.new_page(viewport=VIEWPORT)
                page.goto(url, wait_until="load")
                page.wait_for_selector("canvas", state="visible", timeout=timeout * 1000)   # wasm loaded
                t0, last, key, same = time.time(), None, None, 0
                while True:
                    time.sleep(3.0)
                    last = page.screenshot()
                    masks = classify(_decode(last))
                    k = np.packbits(np.stack(list(masks.values())))
                    same = same + 1 if (key is not None and np.array_equal(k, key)
                                        and min(int(v.sum()) for v in masks.values()) > 0) else 0
                    key = k
                    if same >= settle:
                        break
                    if time.time() - t0 > timeout:
                        log(f"the picture still changed after {timeout:g} s: taking the last screenshot")
                        break
                log(f"viewer settled after {time.time() - t0:.0f} s")
            finally:
                browser.close()
    finally:
        proc.terminate()                 # refsph replay stops its viewer child on SIGTERM
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(last)
    return _decode(last)


def _decode(png: bytes) -> np.ndarray:
    import io
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def save_small(img: np.ndarray, path: Path, width: int = 1000):
    """A smaller copy for the documentation: scaled to `width`, 256-colour palette PNG."""
    from PIL import Image
    im = Image.fromarray(img)
    h = round(im.height * width / im.width)
    im = im.resize((width, h), Image.LANCZOS).quantize(colors=256, method=Image.Quantize.FASTOCTREE)
    path.parent.mkdir(parents=True, exist_ok=True)
    im.save(path, optimize=True)
    return path.stat().st_size


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rrd", type=Path, help="recording to show (default: record a short sessile run)")
    ap.add_argument("--out", type=Path, default=Path("logs/browser_check/viewer.png"), help="screenshot path")
    ap.add_argument("--small", type=Path, help="also write a small copy (1000 px wide) here, e.g. docs/img/viewer.png")
    ap.add_argument("--chromium", default=CHROMIUM, help=f"Chromium executable (default {CHROMIUM})")
    ap.add_argument("--timeout", type=float, default=240.0, help="longest wait for the viewer to settle (s)")
    a = ap.parse_args(argv)
    if not Path(a.chromium).exists():
        print(f"check_viewer: no Chromium at {a.chromium} (Debian: apt-get install chromium)", file=sys.stderr)
        return 2
    rrd = a.rrd or record_short_run(a.out.parent / "run")
    try:
        img = screenshot(rrd, a.out, a.timeout, a.chromium)
    except Exception as e:                 # the viewer could not be served or loaded
        print(f"check_viewer: {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    print(f"screenshot: {a.out} ({img.shape[1]}x{img.shape[0]})")
    if a.small:
        print(f"small copy: {a.small} ({save_small(img, a.small) / 1024:.0f} kB)")
    res = analyse(img)
    print(report(res))
    return 0 if res["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
