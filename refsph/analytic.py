"""Reference shapes of static 2D (planar) drops: circular cap, Young-Laplace sessile drop with gravity, the
paper's elliptic-integral form (section 4.2, Eqs. 22-26, typos corrected) and a drop in one groove of the
sinusoidal wall of section 4.3 (Eq. 28).  Pure functions, SI units, float64.

Formulation (used by every solver here)
---------------------------------------
The interface is traced from the apex (x = 0, top of the drop) to the right contact point by its arc length
s.  psi is the angle of the tangent below the horizontal (the interface descends for 0 < psi < 90 degrees and
overhangs for psi > 90 degrees), z >= 0 is the depth below the apex.  The pressure jump sigma*kappa grows
hydrostatically with depth, so with apex curvature b (1/m) and capillary length lc = sqrt(sigma/(rho g))

    x' = cos psi,   z' = sin psi,   psi' = b + z / lc**2,   I' = z cos psi          (' = d/ds)

psi' > 0 throughout, so psi increases monotonically and the contact point is the event psi = theta; nothing
needs y(x) to be a graph, and 0 < theta < 180 degrees all work.  With half width a = x(end) and height
H = z(end), the liquid area (Green's theorem along the closed contour apex -> contact -> floor -> axis) is

    S = 2 (H a - I(end)).

The code integrates in units of a length ell (sqrt(area) for the sessile drop, x0 for the groove drop):
psi' = beta + Bo z with beta = b ell and Bo = rho g ell**2 / sigma, so g = 0 is allowed (circle).

Elliptic form (paper Eqs. 25-26, corrected)
--------------------------------------------
Measure y upwards from the floor.  The curvature at height y is c0 - y/lc**2, where c0 = b + H/lc**2 is the
curvature AT THE TRIPLE POINT (y = 0): the paper's wording "c0 is the curvature at the triple contact point"
is right for this form (the method notes' guess "apex" is not).  Multiplying psi' = c0 - y/lc**2 by y' and
integrating gives the first integral, in units of lc (Y = lc * curvature):

    Y**2 = B**2 + 4 sin(psi/2)**2 = 4 k0**2 - 4 cos(psi/2)**2,     k0**2 = 1 + B**2/4,  B = b lc.

Substituting cos(psi/2) = k0 sin(phi) gives Y = 2 k0 cos(phi) and dx/lc = (2 Delta - 1/Delta) dphi with
Delta = sqrt(1 - k0**2 sin(phi)**2), i.e. with F the FIRST kind and E the SECOND kind incomplete elliptic
integrals of modulus k0 (parameter m = k0**2 >= 1):

    x / lc = 2 [E(k0, phi) - E(k0, phi0)] - [F(k0, phi) - F(k0, phi0)]               (25)
    y / lc = c0 lc - 2 k0 cos(phi)                                                       (26)

The apex is phi0 = asin(1/k0) (psi = 0, Delta = 0) and phi decreases to phi_c = asin(cos(theta/2)/k0) at the
contact point, where c0 lc = 2 k0 cos(phi_c) (y = 0).  Boundary conditions (22)-(23) read y'(0) = 0 (not
h_drop) and psi(contact) = theta (y'(a) = -tan theta only when theta < 90 degrees).  The area (24) follows
in closed form from integrating psi' = c0 - y/lc**2 along the half profile (cos psi dpsi = c0 dx - y dx/lc**2):

    S = 2 lc**2 [ (x_c/lc) (c0 lc) - sin(theta) ].

scipy's ellipkinc/ellipeinc need m <= 1, so E and F of modulus k0 > 1 are evaluated with the reciprocal
modulus transformation (sin beta = k0 sin phi = cos(psi/2), i.e. beta = pi/2 - psi/2):
F(k0, phi) = F(beta | 1/k0**2) / k0 and E(k0, phi) = k0 E(beta | 1/k0**2) - (k0**2 - 1)/k0 F(beta | 1/k0**2).

Groove drop (section 4.3)
-------------------------
Wall y_w(x) = b (1 - cos(q x)), q = 2 pi / L, groove bottom at x = 0, drop symmetric about x = 0.  At the
right contact point x0 > 0 the wall rises outwards with slope angle alpha = atan(b q sin(q x0)).  The contact
angle is the angle inside the liquid between the wall direction pointing into the wetted part,
-(cos alpha, sin alpha), and the interface direction pointing to the apex, (-cos psi, sin psi); their
cosine is cos(psi + alpha), so the descent angle of the interface at contact is

    psi_c = theta - alpha          (NOT theta + alpha: a wetting film, theta -> 0, must follow the rising wall).

psi_c < 0 (theta below the local wall angle) gives a concave meniscus (b < 0), psi_c = 0 a flat interface.
For a given x0, the apex curvature is shot so that the interface reaches psi = psi_c exactly at x = x0; the
apex height then follows from putting that point on the wall, y_apex = y_w(x0) + z(end); the liquid area is

    S = 2 [ y_apex x0 - I(end) - b (x0 - sin(q x0)/q) ].

groove_drop(area, ...) solves the outer equation S(x0) = area for x0 in (0, L/2] (nested 1D root solves for
the two unknowns apex curvature and x0).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import ellipeinc, ellipkinc

__all__ = [
    "capillary_length",
    "puddle_height",
    "circular_cap",
    "sessile_drop",
    "elliptic_profile",
    "elliptic_vs_shooting",
    "wall_sinusoid",
    "wall_slope_angle",
    "groove_drop_for_x0",
    "groove_drop",
]

_RTOL = 1e-12
_ATOL = 1e-14          # nondimensional lengths are O(1)
_EPS = np.finfo(float).eps


# ----------------------------------------------------------------------------------------------- helpers
def _theta_rad(theta_deg: float) -> float:
    if not 0.0 < theta_deg < 180.0:
        raise ValueError(f"contact angle must satisfy 0 < theta < 180 degrees, got {theta_deg}")
    return math.radians(theta_deg)


def capillary_length(sigma: float, rho: float, g: float) -> float:
    """lc = sqrt(sigma / (rho g)) in m (infinite for g = 0)."""
    return math.sqrt(sigma / (rho * g)) if g > 0 else math.inf


def puddle_height(theta_deg: float, lc: float) -> float:
    """Height of a very wide 2D drop (puddle limit): 2 lc sin(theta/2).

    From the first integral 1 - cos(psi) = b z + z**2/(2 lc**2) with apex curvature b -> 0 at psi = theta."""
    return 2.0 * lc * math.sin(math.radians(theta_deg) / 2.0)


def _mirror(xh: np.ndarray, yh: np.ndarray):
    """Full profile left contact -> apex -> right contact from the apex -> right contact half."""
    return np.concatenate([-xh[::-1], xh[1:]]), np.concatenate([yh[::-1], yh[1:]])


def _shoot(beta: float, bo: float, psi_end: float, dense: bool = False):
    """Nondimensional arc-length Young-Laplace ODE from the apex, stopped at psi = psi_end.

    State (x, z, psi, I) with x' = cos psi, z' = sin psi, psi' = beta + bo z, I' = z cos psi (I = int z dx).
    beta and psi_end must have the same sign (|psi'| >= |beta| then bounds the arc length).
    Returns (s_end, state_end, solution)."""
    if beta == 0.0 or psi_end == 0.0 or math.copysign(1.0, beta) != math.copysign(1.0, psi_end):
        raise ValueError("beta and psi_end must be nonzero and of the same sign")

    def rhs(s, u):
        c = math.cos(u[2])
        return [c, math.sin(u[2]), beta + bo * u[1], u[1] * c]

    def event(s, u):
        return u[2] - psi_end

    event.terminal = True
    event.direction = 1.0 if psi_end > 0 else -1.0
    s_max = 1.05 * abs(psi_end) / abs(beta) + 10.0
    sol = solve_ivp(rhs, (0.0, s_max), [0.0, 0.0, 0.0, 0.0], method="DOP853", rtol=_RTOL, atol=_ATOL,
                    events=event, dense_output=dense)
    if sol.status != 1 or len(sol.t_events[0]) == 0:
        raise RuntimeError(f"shooting did not reach psi = {psi_end} (beta = {beta}, Bo = {bo}): {sol.message}")
    return float(sol.t_events[0][0]), np.asarray(sol.y_events[0][0], float), sol


def _sample(sol, s_end: float, u_end: np.ndarray, n: int):
    """n points uniform in arc length on [0, s_end]; the last point is the exact event state."""
    s = np.linspace(0.0, s_end, n)
    u = sol.sol(s)
    u[:, 0] = 0.0
    u[:, -1] = u_end
    return s, u


def _log_bracket_root(f, t0: float, step: float = 0.25, max_iter: int = 60):
    """Root of a decreasing function f(t): step from t0 (doubling the step) until the sign changes, then
    brentq on the bracket."""
    fa = f(t0)
    if fa == 0.0:
        return t0
    direction = 1.0 if fa > 0 else -1.0
    a, d = t0, step
    for _ in range(max_iter):
        b = a + direction * d
        fb = f(b)
        if fb == 0.0:
            return b
        if (fb > 0) != (fa > 0):
            break
        a, fa = b, fb
        d *= 2.0
    else:
        raise RuntimeError("could not bracket the root")
    lo, hi = min(a, b), max(a, b)
    return brentq(f, lo, hi, xtol=1e-15, rtol=4 * _EPS, maxiter=300)


# ------------------------------------------------------------------------------------------ circle, g = 0
def circular_cap(area: float, theta_deg: float, n: int = 400) -> dict:
    """The g = 0 2D drop: a circular arc of radius R meeting the floor y = 0 at angle theta (0 < theta < 180).

    area = R**2 (theta - sin theta cos theta), half width a = R sin theta, height R (1 - cos theta); the centre
    is at (0, -R cos theta).  The profile (2n - 1 points, uniform in arc length) runs from the left contact
    (-a, 0) over the apex (0, height) to the right contact (a, 0).

    Returns dict(R, half_width, height, apex_curvature, max_half_width, x, y, profile=(x, y), area_check)."""
    th = _theta_rad(theta_deg)
    R = math.sqrt(area / (th - math.sin(th) * math.cos(th)))
    phi = np.linspace(-th, th, 2 * n - 1)
    x = R * np.sin(phi)
    y = R * (np.cos(phi) - math.cos(th))
    return dict(R=R, half_width=R * math.sin(th), height=R * (1.0 - math.cos(th)), apex_curvature=1.0 / R,
                max_half_width=R if th > math.pi / 2 else R * math.sin(th), x=x, y=y, profile=(x, y),
                area_check=R * R * (th - math.sin(th) * math.cos(th)))


# -------------------------------------------------------------------------------------- sessile, shooting
def _sessile_area_nd(beta: float, bo: float, th: float) -> float:
    _, u, _ = _shoot(beta, bo, th)
    return 2.0 * (u[1] * u[0] - u[3])


def sessile_drop(area: float, theta_deg: float, sigma: float, rho: float, g: float, n: int = 400) -> dict:
    """2D sessile drop on the flat floor y = 0 with gravity, by arc-length shooting from the apex.

    Integrates x' = cos psi, z' = sin psi, psi' = b + (rho g / sigma) z (z depth below the apex) with
    solve_ivp (DOP853, rtol 1e-12) until psi = theta (terminal event), and solves for the apex curvature b
    (brentq on log b) so that the enclosed area 2 (H a - int z dx) equals `area`.  Valid for
    0 < theta < 180 degrees (psi runs past 90 degrees for non-wetting drops); g = 0 gives the circular cap.

    Returns dict with
      x, y, profile=(x, y): full profile, 2n - 1 points uniform in arc length, left contact -> apex -> right
                            contact, floor at y = 0, symmetric about x = 0;
      half_x, half_y, half_psi, half_s: apex -> right contact half (psi in rad, s arc length in m);
      half_width (contact half width a), max_half_width, height, apex_curvature (1/m),
      contact_curvature (c0 = b + height/lc**2), area_check (area of the solution from the ODE quadrature),
      bond (rho g area / sigma), lc."""
    th = _theta_rad(theta_deg)
    ell = math.sqrt(area)
    bo = rho * g * area / sigma
    beta_circle = math.sqrt(th - math.sin(th) * math.cos(th))        # unit-area circle: 1/R
    t = _log_bracket_root(lambda t: _sessile_area_nd(math.exp(t), bo, th) - 1.0, math.log(beta_circle))
    beta = math.exp(t)
    s_end, u_end, sol = _shoot(beta, bo, th, dense=True)
    s, u = _sample(sol, s_end, u_end, n)
    H = u_end[1]
    xh, yh = ell * u[0], ell * (H - u[1])
    x, y = _mirror(xh, yh)
    lc = capillary_length(sigma, rho, g)
    b = beta / ell
    return dict(x=x, y=y, profile=(x, y), half_x=xh, half_y=yh, half_psi=u[2], half_s=ell * s,
                half_width=ell * u_end[0], max_half_width=float(xh.max()), height=ell * H, apex_curvature=b,
                contact_curvature=b + (ell * H / lc**2 if g > 0 else 0.0),
                area_check=area * 2.0 * (H * u_end[0] - u_end[3]), bond=bo, lc=lc)


# ------------------------------------------------------------------------------------ elliptic (Eqs. 25-26)
def _FE_k0(k0: float, beta):
    """Paper's F(k0, phi) and E(k0, phi) (first and second kind, modulus k0 >= 1, parameter k0**2) at the
    amplitude phi with k0 sin(phi) = sin(beta), via the reciprocal-modulus transformation."""
    mr = 1.0 / (k0 * k0)
    Fr = ellipkinc(beta, mr)
    Er = ellipeinc(beta, mr)
    return Fr / k0, k0 * Er - (k0 * k0 - 1.0) / k0 * Fr


def _elliptic_nd(B: float, th: float, psi):
    """Eqs. 25-26 in units of lc for apex curvature B = b lc, at tangent angles psi (rad).

    Returns (X, Y_floor, phi, k0, c0lc, area) with Y_floor = y/lc measured up from the floor."""
    k0 = math.sqrt(1.0 + 0.25 * B * B)
    psi = np.asarray(psi, float)
    beta = 0.5 * math.pi - 0.5 * psi                   # sin(beta) = cos(psi/2) = k0 sin(phi)
    phi = np.arcsin(np.cos(0.5 * psi) / k0)
    F0, E0 = _FE_k0(k0, 0.5 * math.pi)                 # apex: phi0 = asin(1/k0)
    F, E = _FE_k0(k0, beta)
    X = 2.0 * (E - E0) - (F - F0)                      # Eq. 25
    curv = np.sqrt(B * B + 4.0 * np.sin(0.5 * psi) ** 2)   # = 2 k0 cos(phi), accurate for small B
    Fc, Ec = _FE_k0(k0, 0.5 * math.pi - 0.5 * th)
    Xc = 2.0 * (Ec - E0) - (Fc - F0)
    c0lc = math.sqrt(B * B + 4.0 * math.sin(0.5 * th) ** 2)  # = 2 k0 cos(phi_c)
    Yf = c0lc - curv                                   # Eq. 26
    area = 2.0 * (Xc * c0lc - math.sin(th))
    return X, Yf, phi, k0, c0lc, area


def elliptic_profile(area: float, theta_deg: float, sigma: float, rho: float, g: float, n: int = 400,
                     apex_curvature: float | None = None) -> dict:
    """The paper's elliptic-integral drop (Eqs. 25-26 with the typos corrected; see the module docstring).

    Needs g > 0.  The apex curvature b (equivalently k0 = sqrt(1 + (b lc)**2 / 4)) is found by brentq from
    the closed-form area S = 2 lc**2 (x_c c0 - sin theta), unless `apex_curvature` is given (then `area` is
    ignored and the resulting area is reported).  The profile is sampled at n values of psi uniform in
    [0, theta] per half.

    Returns dict(x, y, profile=(x, y), half_x, half_y, half_psi, half_phi, half_width, max_half_width,
    height, apex_curvature, contact_curvature c0, k0, phi0, phi_c, area_check, lc)."""
    th = _theta_rad(theta_deg)
    if not g > 0:
        raise ValueError("elliptic_profile needs g > 0 (use circular_cap for g = 0)")
    lc = capillary_length(sigma, rho, g)
    if apex_curvature is None:
        target = area / lc**2
        R0 = math.sqrt(area / (th - math.sin(th) * math.cos(th)))
        t = _log_bracket_root(lambda t: _elliptic_nd(math.exp(t), th, th)[5] - target, math.log(lc / R0))
        B = math.exp(t)
    else:
        B = apex_curvature * lc
    psi = np.linspace(0.0, th, n)
    X, Yf, phi, k0, c0lc, area_nd = _elliptic_nd(B, th, psi)
    X[0] = 0.0
    xh, yh = lc * X, lc * Yf
    yh[-1] = 0.0
    x, y = _mirror(xh, yh)
    return dict(x=x, y=y, profile=(x, y), half_x=xh, half_y=yh, half_psi=psi, half_phi=phi,
                half_width=float(xh[-1]), max_half_width=float(xh.max()), height=float(yh[0]),
                apex_curvature=B / lc, contact_curvature=c0lc / lc, k0=k0, phi0=math.asin(1.0 / k0),
                phi_c=float(phi[-1]), area_check=lc**2 * area_nd, lc=lc)


def elliptic_vs_shooting(area: float, theta_deg: float, sigma: float, rho: float, g: float,
                         n: int = 400) -> dict:
    """Cross-check: solve the same drop independently by shooting (sessile_drop) and by the elliptic form
    (elliptic_profile), then evaluate Eqs. 25-26 at the shooting profile's own tangent angles psi and return
    the largest point distance (m) together with both solutions."""
    th = _theta_rad(theta_deg)
    sd = sessile_drop(area, theta_deg, sigma, rho, g, n=n)
    ep = elliptic_profile(area, theta_deg, sigma, rho, g, n=n)
    lc = ep["lc"]
    X, Yf, *_ = _elliptic_nd(ep["apex_curvature"] * lc, th, sd["half_psi"])
    d = np.hypot(lc * X - sd["half_x"], lc * Yf - sd["half_y"])
    return dict(max_distance=float(d.max()), shooting=sd, elliptic=ep,
                apex_curvature_rel_diff=abs(ep["apex_curvature"] / sd["apex_curvature"] - 1.0),
                height_diff=abs(ep["height"] - sd["height"]), half_width_diff=abs(ep["half_width"] - sd["half_width"]))


# ----------------------------------------------------------------------------------- groove (Eq. 28)
def wall_sinusoid(x, b: float, L: float):
    """Paper Eq. 28: y_w(x) = b (1 - cos(2 pi x / L)); groove bottom at x = 0, crests at x = +-L/2."""
    return b * (1.0 - np.cos(2.0 * math.pi * np.asarray(x, float) / L))


def wall_slope_angle(x, b: float, L: float):
    """Slope angle of the wall, atan(dy_w/dx) = atan(b q sin(q x)) (positive where the wall rises with x)."""
    q = 2.0 * math.pi / L
    return np.arctan(b * q * np.sin(q * np.asarray(x, float)))


def _groove_solve_x0(x0: float, th: float, sigma: float, rho: float, g: float, b: float, L: float,
                     dense: bool = False):
    """Apex curvature (nondimensional, unit x0) whose profile reaches psi_c = theta - alpha(x0) at x = x0.

    Returns (beta, psi_c, alpha, bo, s_end, u_end, sol); beta = 0 means a flat interface."""
    alpha = float(wall_slope_angle(x0, b, L))
    psi_c = th - alpha
    bo = rho * g * x0 * x0 / sigma
    if abs(psi_c) < 1e-13:
        return 0.0, psi_c, alpha, bo, 1.0, np.array([1.0, 0.0, psi_c, 0.0]), None
    sgn = 1.0 if psi_c > 0 else -1.0

    def f(t):
        return _shoot(sgn * math.exp(t), bo, psi_c)[1][0] - 1.0

    t0 = math.log(max(abs(math.sin(psi_c)), 1e-2))     # circle guess: x(psi_c) = sin(psi_c) / beta
    t = _log_bracket_root(f, t0)
    beta = sgn * math.exp(t)
    s_end, u_end, sol = _shoot(beta, bo, psi_c, dense=dense)
    return beta, psi_c, alpha, bo, s_end, u_end, sol


def _groove_area(x0, u_end, b, L):
    q = 2.0 * math.pi / L
    y_apex = float(wall_sinusoid(x0, b, L)) + x0 * u_end[1]
    return 2.0 * (y_apex * x0 - x0 * x0 * u_end[3] - b * (x0 - math.sin(q * x0) / q)), y_apex


def groove_drop_for_x0(x0: float, theta_deg: float, sigma: float, rho: float, g: float, b: float, L: float,
                       n: int = 400) -> dict:
    """Drop in the groove of y_w = b (1 - cos(2 pi x / L)) whose right contact point is at x0 (0 < x0 <= L/2).

    The interface descends at psi_c = theta - alpha(x0) at the contact (contact angle from the LOCAL wall
    tangent, see the module docstring); the apex curvature is shot so that psi = psi_c is reached exactly at
    x = x0, and the apex height puts that point on the wall.

    Returns dict(x, y, profile=(x, y) left contact -> apex -> right contact, half_x, half_y, half_psi, x0,
    apex_height, apex_curvature (1/m, < 0 for a concave meniscus), contact_height y_w(x0), alpha_contact,
    psi_contact (rad), wall_x, wall_y (one wavelength, -L/2..L/2), area, area_check, min_clearance
    (min of profile minus wall, <= 0 only at the contacts), valid (profile nowhere below the wall))."""
    th = _theta_rad(theta_deg)
    if not 0.0 < x0 <= 0.5 * L * (1 + 1e-12):
        raise ValueError("x0 must lie in (0, L/2]")
    beta, psi_c, alpha, bo, s_end, u_end, sol = _groove_solve_x0(x0, th, sigma, rho, g, b, L, dense=True)
    if sol is None:                                     # flat interface
        s = np.linspace(0.0, 1.0, n)
        u = np.zeros((4, n))
        u[0] = s
    else:
        s, u = _sample(sol, s_end, u_end, n)
    area, y_apex = _groove_area(x0, u_end, b, L)
    xh, yh = x0 * u[0], y_apex - x0 * u[1]
    x, y = _mirror(xh, yh)
    clearance = yh[:-1] - wall_sinusoid(xh[:-1], b, L)
    wall_x = np.linspace(-0.5 * L, 0.5 * L, 801)
    min_clear = float(clearance.min()) if len(clearance) else 0.0
    return dict(x=x, y=y, profile=(x, y), half_x=xh, half_y=yh, half_psi=u[2], half_s=x0 * s, x0=x0,
                apex_height=y_apex, apex_curvature=beta / x0, contact_height=float(wall_sinusoid(x0, b, L)),
                alpha_contact=alpha, psi_contact=float(u_end[2]), wall_x=wall_x, wall_y=wall_sinusoid(wall_x, b, L),
                area=area, area_check=area, min_clearance=min_clear, valid=min_clear >= -1e-9 * L,
                bond=bo, lc=capillary_length(sigma, rho, g))


def groove_drop(area: float, theta_deg: float, sigma: float, rho: float, g: float, b: float, L: float,
                n: int = 400, x0_bracket: tuple[float, float] | None = None) -> dict:
    """2D drop of liquid area `area` (m^2) sitting in the groove x = 0 of the wall y = b (1 - cos(2 pi x/L)).

    Unknowns apex curvature and contact half width x0: for each x0 the apex curvature is shot so that the
    profile meets the wall at x0 with the local-tangent contact angle theta (groove_drop_for_x0); brentq on
    x0 in (0, L/2] (or `x0_bracket`) then matches the area between the profile and the wall.  Raises
    ValueError if the area does not fit in one groove (larger than the area with x0 = L/2).

    Returns the dict of groove_drop_for_x0 with area_check the liquid area of the solution."""
    th = _theta_rad(theta_deg)
    lo, hi = x0_bracket if x0_bracket is not None else (1e-4 * L, 0.5 * L)

    def f(x0):
        *_, u_end, _ = _groove_solve_x0(x0, th, sigma, rho, g, b, L)
        return _groove_area(x0, u_end, b, L)[0] - area

    flo, fhi = f(lo), f(hi)
    if flo > 0 or fhi < 0:
        raise ValueError(f"area {area:g} m^2 is outside [{flo + area:g}, {fhi + area:g}] reachable for "
                         f"x0 in [{lo:g}, {hi:g}] m")
    x0 = brentq(f, lo, hi, xtol=1e-14 * L, rtol=4 * _EPS, maxiter=300)
    return groove_drop_for_x0(x0, theta_deg, sigma, rho, g, b, L, n=n)
