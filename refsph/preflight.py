"""Checks made before a run does any work: the scene name, the scale of the scene (particle count, memory,
derived quantities), input files, the output folder and its lock.  Every failure raises `PreflightError`
(a `SceneError`: one line naming the field, option or file and the allowed range), so the command line ends
with exit status 2 and nothing written.

Limits (documented here, checked by `check_scene`):

* scene name: a plain name of 1 to 100 characters from [A-Za-z0-9._-], not '.' or '..' (it is the output
  folder under logs/);
* particle count: at most MAX_PARTICLES = 2e6 fluid + dummy particles, estimated from the scene before
  anything is built (nx x ny fluid lattice plus wall.layers rows of dummies around a closed box), and the
  memory estimate (BYTES_PER_PARTICLE = 4 kB a particle: pair lists of about 20 neighbours with their
  distances, kernel values and forces) at most half the physical memory;
* derived quantities: dx, dx^2, the kernel-gradient scale 1/h^3, the particle masses rho dx^2, c^2, the
  stiffnesses B = rho c^2/gamma, the background pressure, the pressure and surface-tension accelerations
  and the first time step must be finite and positive (no overflow to inf, no underflow to 0); the
  hydrostatic pressure rho_l g box_y and the lump's capillary pressure sigma/(min(lump_x, lump_y)/2) must
  not exceed the liquid stiffness B_l (beyond it the weakly compressible liquid is compressed by more than
  10% and the run is not the intended one);
* room to rest: a sessile lump with a contact model must leave REST_GAP_H = 2h of gas beside and above its
  Young-Laplace drop at theta_eq (`check_rest_drop_fits`);
* input files (scene TOML): a regular file of at most MAX_SCENE_FILE_BYTES = 1 MB, nested at most as deep as
  the TOML reader can parse; checkpoints: a regular file of at most MAX_CHECKPOINT_BYTES = 4 GB.
"""
from __future__ import annotations

import errno
import math
import os
import re
import shutil
import sys
from pathlib import Path

from .scene import SceneError
from .timestep import gas_sound_speed

MAX_NAME = 100
MAX_PARTICLES = 2_000_000
BYTES_PER_PARTICLE = 4096
MAX_SCENE_FILE_BYTES = 1_000_000
MAX_CHECKPOINT_BYTES = 4_000_000_000
LOCK_NAME = ".refsph.lock"
_NAME = re.compile(r"[A-Za-z0-9._-]+")
# every file a run writes into its output folder (the recording of a resumed run is run-from-step-N.rrd)
OUTPUT_FILES = ("summary.json", "state.npz", "checkpoint.npz", "run.rrd")
TEMP_PATTERNS = (".checkpoint.npz.*.tmp", ".state.npz.*.tmp", ".summary.json.*.tmp")


class PreflightError(SceneError):
    """A run that must not start (one-line message naming the field, option or file and the limit)."""


# --- scene ---------------------------------------------------------------------------------------------
def check_name(name, field: str = "name") -> str:
    """`name` if it is a plain name usable as a folder; PreflightError otherwise."""
    rule = f"allowed: 1 to {MAX_NAME} characters from A-Z a-z 0-9 . _ -, not '.' or '..'"
    if not isinstance(name, str):
        raise PreflightError(f"{field} = {name!r}: must be a string ({rule})")
    if "\x00" in name:
        raise PreflightError(f"{field} = {name!r}: contains a NUL character ({rule})")
    if not name:
        raise PreflightError(f"{field} = '': empty ({rule})")
    if len(name) > MAX_NAME:
        raise PreflightError(f"{field} = {name[:20]!r}...: {len(name)} characters ({rule})")
    if name in (".", "..") or not _NAME.fullmatch(name):
        bad = sorted({c for c in name if not _NAME.fullmatch(c)})
        what = f"character(s) {''.join(bad)!r} not allowed" if bad else "not a folder name"
        raise PreflightError(f"{field} = {name!r}: {what} (it names the output folder; {rule})")
    return name


def _mul(*v) -> float:
    out = 1.0
    try:
        for a in v:
            out *= a
    except OverflowError:
        return math.inf
    return out


def _sq(v) -> float:
    try:
        return v * v
    except OverflowError:
        return math.inf


def _div(a, b) -> float:
    try:
        return a / b
    except ZeroDivisionError:
        return math.inf if a else math.nan
    except OverflowError:
        return math.inf


def estimate_particles(scene) -> tuple[float, float]:
    """(fluid, dummy) particle counts the scene builds, estimated without building (floats: no huge ints)."""
    dx = _div(scene.box_x, scene.nx)
    nx, ny = float(scene.nx), _div(scene.box_y, dx)
    nf = _mul(nx, ny)
    if scene.boundary == "box":
        L = 2.0 * scene.method.wall.layers
        nw = _mul(nx + L, ny + L) - nf
    else:
        nw = 0.0
    return nf, nw


def _physical_memory() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):               # pragma: no cover
        return math.inf


def check_scene(scene) -> None:
    """Name, particle count, memory estimate and derived quantities of `scene` (module docstring)."""
    check_name(scene.name)
    nf, nw = estimate_particles(scene)
    n = nf + nw
    if not n <= MAX_PARTICLES:
        raise PreflightError(f"nx = {scene.nx}, box_x = {scene.box_x!r} m, box_y = {scene.box_y!r} m: about "
                             f"{n:.3g} particles ({nf:.3g} fluid + {nw:.3g} dummy); the limit is {MAX_PARTICLES:.0e} "
                             f"(lower nx or box_y)")
    mem, phys = n * BYTES_PER_PARTICLE, _physical_memory()
    if mem > 0.5 * phys:
        raise PreflightError(f"nx = {scene.nx}, box_y = {scene.box_y!r} m: about {n:.3g} particles need about "
                             f"{mem / 1e9:.3g} GB, more than half the memory of this machine ({phys / 1e9:.3g} GB)")
    s, n = scene, scene.method.numerics
    dx = _div(s.box_x, s.nx)
    h = n.h_factor * dx
    try:                                                   # the scene's own rule (timestep.gas_sound_speed, D37)
        c_g = n.c_g if n.c_g > 0 else gas_sound_speed(n.c_g_rule, n.c_l, s.rho_l, s.rho_g, n.gamma_l, n.gamma_g, h,
                                                      s.sigma, n.cfl_c, n.cfl_s)
    except (OverflowError, ZeroDivisionError):
        c_g = math.inf
    B_l = _div(_mul(s.rho_l, _sq(n.c_l)), n.gamma_l)
    B_g = _div(_mul(s.rho_g, _sq(c_g)), n.gamma_g)
    rho_min, B_max = min(s.rho_l, s.rho_g), max(B_l, B_g)
    derived = [
        ("dx = box_x/nx", "box_x, nx", dx),
        ("dx^2", "box_x, nx", _sq(dx)),
        ("1/h^3 (kernel gradient)", "box_x, nx, numerics.h_factor", _div(1.0, _mul(h, h, h))),
        ("box diagonal^2", "box_x, box_y", _sq(s.box_x) + _sq(s.box_y)),
        ("liquid particle mass rho_l dx^2", "rho_l, box_x, nx", _mul(s.rho_l, _sq(dx))),
        ("gas particle mass rho_g dx^2", "rho_g, box_x, nx", _mul(s.rho_g, _sq(dx))),
        ("c_l^2", "numerics.c_l", _sq(n.c_l)),
        ("c_g^2", "numerics.c_g, numerics.c_l, rho_l, rho_g", _sq(c_g)),
        ("B_l = rho_l c_l^2/gamma_l", "rho_l, numerics.c_l, numerics.gamma_l", B_l),
        ("B_g = rho_g c_g^2/gamma_g", "rho_g, numerics.c_g, numerics.gamma_g", B_g),
        ("pressure acceleration B/(rho h)", "rho_l, rho_g, numerics.c_l, numerics.c_g, box_x, nx",
         _div(B_max, _mul(rho_min, h))),
    ]
    if n.background_pressure > 0:
        derived.append(("background pressure P_b", "numerics.background_pressure, rho_l, numerics.c_l",
                        _mul(n.background_pressure, B_l)))
    if s.sigma > 0:
        derived.append(("surface-tension acceleration sigma/(rho h^2)", "sigma, rho_l, rho_g, box_x, nx",
                        _div(s.sigma, _mul(rho_min, h, h))))
    if s.gravity > 0:
        derived.append(("hydrostatic pressure rho_l g box_y", "rho_l, gravity, box_y", _mul(s.rho_l, s.gravity, s.box_y)))
    for what, fields_, v in derived:
        if not (math.isfinite(v) and v >= sys.float_info.min):
            raise PreflightError(f"{fields_}: {what} = {v:.3g} is not a finite positive float64 (out-of-range "
                                 f"scale; allowed: every derived quantity finite and above {sys.float_info.min:.3g})")
    if s.gravity > 0 and _mul(s.rho_l, s.gravity, s.box_y) > B_l:
        raise PreflightError(f"gravity = {s.gravity!r} m/s^2: the hydrostatic pressure rho_l g box_y = "
                             f"{_mul(s.rho_l, s.gravity, s.box_y):.3g} Pa exceeds the liquid stiffness B_l = {B_l:.3g} Pa "
                             f"(allowed range [0, {_div(B_l, _mul(s.rho_l, s.box_y)):.3g}] m/s^2 for this rho_l, "
                             f"numerics.c_l, box_y)")
    r_lump = 0.5 * min(s.lump_x, s.lump_y)
    if s.sigma > 0 and _div(s.sigma, r_lump) > B_l:
        raise PreflightError(f"sigma = {s.sigma!r} N/m: the lump's capillary pressure sigma/(min(lump_x, lump_y)/2) "
                             f"= {_div(s.sigma, r_lump):.3g} Pa exceeds the liquid stiffness B_l = {B_l:.3g} Pa "
                             f"(allowed range [0, {_mul(B_l, r_lump):.3g}] N/m for this rho_l, numerics.c_l and lump)")
    from .timestep import select_time_step, time_step_criteria
    mus = [(s.rho_l, s.mu_l), (s.rho_g, s.mu_g)]
    rho_over_mu = min((_div(r, m) for r, m in mus if m > 0), default=math.inf)
    try:
        dt, _ = select_time_step(time_step_criteria(h, max(n.c_l, c_g), 0.0, rho_min, s.sigma, rho_over_mu,
                                                    n.cfl_c, n.cfl_s, n.cfl_mu))
    except (OverflowError, ZeroDivisionError, ValueError):
        dt = math.nan
    if not (math.isfinite(dt) and dt >= sys.float_info.min and math.isfinite(_mul(dt, max(n.c_l, c_g)))):
        raise PreflightError(f"numerics.c_l, numerics.c_g, sigma, mu_l, mu_g, box_x, nx: the first time step dt = {dt:.3g} s is not a "
                             f"finite positive float64 (out-of-range scale)")

    check_rest_drop_fits(s)


REST_GAP_H = 2.0        # gas the rest drop must leave beside it and above it, in h (check_rest_drop_fits)


def check_rest_drop_fits(s) -> None:
    """A sessile lump with a contact model must have room to come to rest: the Young-Laplace drop of its area at
    theta_eq (with gravity; `analytic.sessile_drop`), centred on the lump, must stay REST_GAP_H h from the side
    walls and the ceiling, else the walls' dummies hold it and the run answers another question.  (By the lump's
    nominal area the default 6 x 3 mm box leaves 3h at 50x25 and 6h at 100x50 beside the 60 deg drop; a 45 deg
    drop needs 6.25 mm at 50x25, a 30 deg one 7.6 mm.)"""
    if s.kind != "sessile" or s.boundary != "box" or not s.contact_on or not s.sigma > 0:
        return
    if s.lump_x >= s.box_x or s.lump_y >= s.box_y:
        return                                            # a lump that fills the box: the builder says so
    from .analytic import sessile_drop
    try:
        d = sessile_drop(s.lump_x * s.lump_y, s.theta_eq_deg, s.sigma, s.rho_l - s.rho_g, s.gravity, n=200)
        width, height = float(d["x"].max() - d["x"].min()), float(d["y"].max())
    except (ValueError, ArithmeticError, RuntimeError):
        return                                            # no rest shape to compare with: nothing to refuse
    if not (math.isfinite(width) and math.isfinite(height)):
        return
    gap = REST_GAP_H * s.method.numerics.h_factor * s.box_x / s.nx
    side = 0.5 * s.box_x - abs(s.lump_offset_x) - 0.5 * width
    if side < gap:
        need = width + 2.0 * (gap + abs(s.lump_offset_x))
        raise PreflightError(f"box_x = {s.box_x!r} m: the drop at rest (theta_eq = {s.theta_eq_deg:g} deg, lump "
                             f"{s.lump_x:g} x {s.lump_y:g} m) is {width * 1e3:.3g} mm wide and would come within "
                             f"{REST_GAP_H:g}h of a side wall (allowed: box_x >= {need:.4g} m, with nx for the same dx)")
    if s.box_y - height < gap:
        raise PreflightError(f"box_y = {s.box_y!r} m: the drop at rest (theta_eq = {s.theta_eq_deg:g} deg) is "
                             f"{height * 1e3:.3g} mm high and would come within {REST_GAP_H:g}h of the ceiling "
                             f"(allowed: box_y >= {height + gap:.4g} m)")


# --- input files ---------------------------------------------------------------------------------------
def check_input_file(path, what: str, limit: int) -> Path:
    """`path` as a Path if it is an existing regular file of at most `limit` bytes; PreflightError otherwise."""
    p = Path(path)
    where = f"{what} {str(p)!r}"
    try:
        st = p.stat()
    except FileNotFoundError:
        raise PreflightError(f"{where}: cannot be read (No such file or directory)") from None
    except OSError as e:
        raise PreflightError(f"{where}: cannot be read ({e.strerror or e})") from None
    import stat as _stat
    if _stat.S_ISDIR(st.st_mode):
        raise PreflightError(f"{where}: cannot be read (Is a directory)")
    if not _stat.S_ISREG(st.st_mode):
        raise PreflightError(f"{where}: not a regular file (a device, pipe or socket; allowed: a regular file)")
    if st.st_size > limit:
        raise PreflightError(f"{where}: {st.st_size} bytes, above the limit of {limit} bytes")
    return p


def load_scene_file(path):
    """Scene from a TOML file (refsph.scenes.load_toml) after the file checks; too deep nesting is an error."""
    from .scenes import load_toml
    check_input_file(path, "scene file", MAX_SCENE_FILE_BYTES)
    try:
        return load_toml(path)
    except RecursionError:
        raise PreflightError(f"scene file {str(path)!r}: nested too deep to be a scene (case fields are top-level "
                             f"keys, method fields in [method.*] tables)") from None
    except MemoryError:
        raise PreflightError(f"scene file {str(path)!r}: too large to be parsed") from None


# --- output folder -------------------------------------------------------------------------------------
def _limits(folder: Path) -> tuple[int, int]:
    """(longest file name, longest path) of the file system holding `folder` (or its nearest existing parent)."""
    p = folder
    while not os.path.exists(p) and p != p.parent:
        p = p.parent
    try:
        return os.pathconf(p, "PC_NAME_MAX"), os.pathconf(p, "PC_PATH_MAX")
    except (OSError, ValueError, AttributeError):                 # pragma: no cover
        return 255, 4096


def pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:                                                # pragma: no cover
        return False
    return True


def read_lock(folder: Path):
    """The pid holding `folder`'s lock file (None: no lock; -1: unreadable content)."""
    try:
        text = (Path(folder) / LOCK_NAME).read_text().split()
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError):
        return -1
    try:
        return int(text[0])
    except (IndexError, ValueError):
        return -1


def _in_use(folder: Path, option: str):
    pid = read_lock(folder)
    if pid is not None and pid > 0 and pid_alive(pid):
        raise PreflightError(f"{option} {str(folder)!r}: in use by another refsph run (pid {pid}, lock file "
                             f"{LOCK_NAME}); wait for it to end or choose another --out")


def check_output_dir(folder, option: str = "--out", need_bytes: float = 0.0, extra_names=()) -> Path:
    """The output folder can be used: an existing directory or creatable, writable, not in use by another run,
    no output name taken by a directory, paths within the file system's limits and UTF-8, `need_bytes` free.
    Writes nothing (run() creates the folder and takes the lock)."""
    out = Path(folder)
    where = f"{option} {str(out)!r}"
    try:
        str(out).encode("utf-8")
    except UnicodeEncodeError:
        raise PreflightError(f"{where}: not valid UTF-8 (the outputs' paths are written as UTF-8 text; allowed: a "
                             f"UTF-8 path)") from None
    if "\x00" in str(out):
        raise PreflightError(f"{where}: contains a NUL character")
    name_max, path_max = _limits(out)
    names = list(OUTPUT_FILES) + [LOCK_NAME, f".checkpoint.npz.{2 ** 22}.tmp"] + list(extra_names)
    longest = max(len(os.fsencode(n)) for n in names)
    for part in out.parts:
        if len(os.fsencode(part)) > name_max:
            raise PreflightError(f"{option} {str(out)[:40]!r}...: a folder name of {len(os.fsencode(part))} bytes, "
                                 f"above the file system's limit of {name_max}")
    full = len(os.fsencode(os.path.abspath(out))) + 1 + longest
    if full >= path_max:
        raise PreflightError(f"{option} {str(out)[:40]!r}...: its output paths are {full} bytes long, above the file "
                             f"system's limit of {path_max - 1}")
    if os.path.lexists(out):
        if not os.path.isdir(out):
            raise PreflightError(f"{where}: exists and is not a directory")
        if not os.access(out, os.W_OK | os.X_OK):
            raise PreflightError(f"{where}: not writable (Permission denied)")
        for n in names:
            q = out / n
            if os.path.isdir(q):
                raise PreflightError(f"{where}: {n} is a directory (the run writes a file of that name); remove or "
                                     f"rename it, or choose another --out")
        _in_use(out, option)
        base = out
    else:
        base = out.parent
        while not os.path.lexists(base) and base != base.parent:
            base = base.parent
        if not os.path.isdir(base):
            raise PreflightError(f"{where}: cannot be created ({base} is not a directory)")
        if not os.access(base, os.W_OK | os.X_OK):
            raise PreflightError(f"{where}: cannot be created ({base}: Permission denied)")
    if need_bytes > 0:
        try:
            free = shutil.disk_usage(base).free
        except OSError:                                           # pragma: no cover
            free = math.inf
        if free < need_bytes:
            raise PreflightError(f"{where}: {free / 1e6:.3g} MB free, the run needs about {need_bytes / 1e6:.3g} MB "
                                 f"(checkpoint, state and recording)")
    return out


def expected_output_bytes(nf: int, nw: int, frames: float, record: bool) -> float:
    """About the bytes a run writes: two checkpoints (the last and its temporary copy), the state, and with
    a recording about 40 bytes per particle and frame."""
    ckpt = 200.0 * nf + 40.0 * nw + 1e5
    return 2 * ckpt + 60.0 * nf + (40.0 * (nf + nw) * frames + 1e5 if record else 0.0)


class OutputLock:
    """One run per output folder: `folder/.refsph.lock` created with O_EXCL holding the pid.  A lock of a pid
    that no longer runs (a killed run) is taken over; `note` says so."""

    def __init__(self, folder, option: str = "--out"):
        self.path = Path(folder) / LOCK_NAME
        self.option, self.note, self.held = option, None, False

    def acquire(self):
        for attempt in range(2):
            try:
                fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                pid = read_lock(self.path.parent)
                if pid is not None and pid > 0 and pid_alive(pid) or attempt:
                    raise PreflightError(f"{self.option} {str(self.path.parent)!r}: in use by another refsph run (pid "
                                         f"{pid}, lock file {LOCK_NAME}); wait for it to end or choose another "
                                         f"--out") from None
                try:
                    self.path.unlink()
                except FileNotFoundError:
                    pass
                self.note = (f"note: took over the stale lock of pid {pid} in {str(self.path.parent)!r} (that run "
                             f"no longer runs)")
                continue
            except OSError as e:
                raise PreflightError(f"{self.option} {str(self.path.parent)!r}: cannot write into it "
                                     f"({e.strerror or errno.errorcode.get(e.errno, e)})") from None
            with os.fdopen(fd, "w") as f:
                f.write(f"{os.getpid()}\n")
            self.held = True
            return self

    def release(self):
        if self.held:
            self.held = False
            try:
                if read_lock(self.path.parent) == os.getpid():
                    self.path.unlink()
            except OSError:
                pass


def remove_stale_temporaries(folder) -> list[str]:
    """Remove the temporary files (.checkpoint.npz.<pid>.tmp, ...) of runs that no longer run; their names."""
    gone = []
    for pat in TEMP_PATTERNS:
        for q in Path(folder).glob(pat):
            try:
                pid = int(q.name.rsplit(".", 2)[-2])
            except ValueError:
                continue
            if pid != os.getpid() and not pid_alive(pid):
                try:
                    q.unlink()
                    gone.append(q.name)
                except OSError:
                    pass
    return gone
