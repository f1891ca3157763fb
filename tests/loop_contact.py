"""The contact-line stages of the virtual-interface method, on the flat floor y = 0 and on the curved floor of
Eq. 28, re-implemented in plain Python loops with the `math` module only (and `bisect` to search a sorted
list; it does not import refsph or numpy); used by tests/loop_reference.py.

Formulas (section 3.3 and Fig. 4 of the paper; a RIGHT contact point (side +1) has the liquid on its -x side,
a LEFT one (side -1) on its +x side; tau_w = side (1, 0) points from the liquid to the gas, n_w = (0, 1)):
  boundary particles (section 3.3 step 1, first-layer rule, D7): at x^n the fluid particles with an
      other-colour neighbour (W > 0; the dummies coloured by the previous step's typing, input.wall_colour)
  triple points (section 3.3 steps 2-3): the first-layer liquid (y < 1.5 dx) split into runs along x
      (a gap > 2.5 dx starts a new drop; consecutive runs merged when the liquid within 2.5 dx of the floor
      bridges their gap in steps <= 2.5 dx); per run and side, among the interface particles within 1.25 dx
      of the run's x range and not farther than 2.5 dx inside its end (gas: anywhere), first those with
      y < 1.5 dx, if none y < 2.5 dx: l = the liquid one farthest out (largest side x), g = the gas one
      least far out with side x >= side x_l - 2 dx; p = (x_l + x_g)/2 (x_l without g), p' = (p_x, 0)
  dummy typing (Eq. 27, Fig. 4): theta' = theta_eq + delta_theta; the desired line leaves the wall at
      p' along t_up = cos(theta') (-tau_w) + sin(theta') n_w; through p' as printed (`paper`), or (D14)
      through p, i.e. from p' + tau_w p_y cot(theta'); a dummy at x is liquid iff
      cross(t_up, x - p') cross(tau_w, n_w) > 0 for both contact points of its drop and it lies within
      3h + layers dx of the wetted segment [p'_left, p'_right] (one contact point: of p'); else gas
  Eq. 21: f^a_i = -delta kappa_i |gradC_i| tau_w on the liquid particles with normals within r_v of p'
  measured-angle force (Eq. 19 as the force, D20, read by the arc sensor, D22): interface points = midpoints
      of the fluid liquid-gas pairs closer than 1.5 dx at x^{n+1}; per drop with two contact points,
      mid = (p'_left,x + p'_right,x)/2 and the points with x within 12 dx of the wetted segment; per side
      (side (x - mid) > 0):
        curvature k: Pratt's circle of the side's points with 1.5 dx <= y <= 12 dx (at least 5; centred,
          in dx units): the smallest root eta >= 0 of det(M - eta B) = 0 (M = mean z z^T, z = (x^2 + y^2,
          x, y, 1), B the Pratt constraint D^2 + E^2 - 4AF), by Newton from eta = 0; centre
          c = ((Myy - eta) Mxz - Mxy Myz, (Mxx - eta) Myz - Mxy Mxz) / (2 det), R^2 = |c|^2 + Mz + 2 eta;
          k = +1/R if side (c . n) > 0 (convex liquid), else -1/R, with t the points' principal axis
          (pointing up) and n = t rotated by +90 deg
        angle: the side's points with 1.5 dx <= y <= 6 dx (at least 4), centred, in their principal frame
          (s, w); w(s) = c0 + c1 s + g(s), g(s) = (1 - sqrt(1 - K^2 s^2))/K the circle of K = side k dx
          through the origin (c0, c1 by least squares); with gravity (D36) g is the Young-Laplace curve of
          curvature K(s, w) = side dx (k_m + dx G.(s t + w n)), G = (rho_l - rho_g) g / sigma, k_m = k +
          dx G.(m - c) (k holds at the centroid c of the curvature band, m the angle band's centroid): on the
          sampling grid with s = 0 inserted, outwards from 0 in both directions, sin psi = int K ds and
          w = int tan psi ds by the trapezoidal rule, K from w = 0 and then once from that w, nan from
          the first |sin psi| >= 1 outwards, g and g' at s by linear interpolation; sampled at 1000 points from
          min(s) - 18 to max(s)
          and crossed with the floor (the last sign change of y, linear in between); tangent
          t + w'(s0) n, theta = atan2(t_y, -side t_x) (the tangent turned to point away from the wall)
        F = sigma (cos theta_eq - cos theta) (0 where theta is nan), spread along tau_w over the liquid
        particles with normals within r_v of p' by |gradC|: f_i = F |gradC_i| tau_w / sum_k |gradC_k| V_k

The curved floor (section 4.3, Eqs. 28-30; the solver's walls and contact.curved; D14, D15, D34):
  the curve: Eq. 28, y = b (1 - cos(2 pi (x - box_x/2)/L)) over [0, box_x] (groove bottom at the box centre);
      the solver samples it, and the loops reproduce the sampling: a dense polyline of ceil(box_x/dx) 64 + 1
      points evenly spaced in x (numpy.linspace's rounding), its cumulative chord length s (S the total);
      N = round(S/dx) surface points at s_k = (k + 1/2) S/N, placed by linear interpolation in s on the dense
      polyline and then put on the curve (y = f(x)); Eqs. 29-30 at them by central differences,
      tau_k = (x_{k+1} - x_{k-1})/|..| (left -> right), n_k = tau_k turned by +90 deg (into the fluid), the
      end points with ghost neighbours mirrored in x.  The sampling matters: with the dense polyline at 256
      points per dx instead of 64, p' and tau_w move by about 1e-9 (tau_w) and the triple points fail the
      comparator's rtol of 1e-10 (11.6 x the tolerance), at 16 per dx 185 x; the exact sinusoid is farther
      off still (the chord of a surface segment lies up to kappa dx^2/8 = 1e-2 dx under the curve)
  projection of a point q (walls.project_on_curve): the nearest surface point k, then the two segments
      (k-1, k) and (k, k+1) (clipped to the curve; the end segments extended beyond the ends), on each the foot
      at t = (q - x_a).(x_b - x_a)/|x_b - x_a|^2 clipped to [0, 1]; the nearer foot wins (the first on a tie);
      s = s_a + t (s_b - s_a), tangent = the normalised (1 - t) tau_a + t tau_b, normal = it turned by +90 deg,
      signed distance = |q - foot|, negative where (q - foot).n < 0
  the dummies' wall frames: every curve dummy hangs from the curve by (s_f, d), the arc position of its foot
      and its depth.  They are not in input.npz; the loops rebuild the layers as the solver does and take
      (s_f, d) of the rebuilt dummy that coincides with each input dummy (within 1e-9 dx, else an error):
      layer l = 1..layers is the dense polyline offset by d = (l - 1/2) dx along -n (n from central
      differences of the dense points, one-sided at the ends), with its points nearer than d to the dense
      points cut (D15; no point is cut under the groove-mid curve, whose smallest radius L^2/(4 pi^2 b) is
      11 dx), each piece resampled at round(length/dx) points evenly along its own chord length, s_f
      interpolated there from the dense polyline's s.  The dummies with x < 0, x > box_x or y > box_y are the
      side walls' and the ceiling's (no foot on the curve)
  boundary particles: as on the flat floor
  triple points (contact.curved.contact_points_curved): the flat rule with the height y replaced by the signed
      distance to the curve and the along-wall x by the foot's arc position s; p as on the flat floor,
      p' = the foot of p, tau_w = side (the tangent there), n = the normal there
  dummy typing (Eq. 27 with the local tangent; contact.curved.type_dummies_curved): D14 moves the line's wall
      point to p' + tau_w ((p - p').n) cot(theta') projected back on the curve, tau_w and n re-taken there;
      a curve dummy (s_f, d) is placed in each contact point's unrolled wall frame,
      u = p'_line + (s_f - s_line) side tau_w - d n (s_line the arc position of the line's wall point), and is
      liquid iff u is on the liquid side of both lines of its drop (the flat test, with the local tau_w and n)
      and hypot(max(s_a - s_f, 0, s_f - s_b), d) < 3h + layers dx, [s_a, s_b] the arcs of the drop's lines;
      the side-wall and ceiling dummies by the flat rule on their positions
  Eq. 21: as on the flat floor, with p' and tau_w of the curve
"""
from __future__ import annotations

import bisect
import math

GAS, LIQUID = 0, 1
LEFT, RIGHT = -1, 1
CONTACT_ARRAYS = ("side", "drop", "l", "g", "p", "p_wall", "tangent", "normal")


# ---------------------------------------------------------------------------------------------------------------
# boundary particles, triple points, dummy typing (at x^n)
def boundary_particles(x, colour, nf, kern):
    """The first-layer rule: fluid particles with a neighbour of another colour (both coloured, W > 0)."""
    out = []
    for i in range(nf):
        found = False
        for j in range(len(x)):
            if j == i or colour[j] < 0 or colour[j] == colour[i]:
                continue
            rx, ry = x[i][0] - x[j][0], x[i][1] - x[j][1]
            r2 = rx * rx + ry * ry
            if kern.inside(r2) and kern.W(r2) > 0:
                found = True
                break
        out.append(found)
    return out


def _runs(xs, gap):
    """Sorted x values split where consecutive ones are more than `gap` apart: [(lo, hi), ...]."""
    xs = sorted(xs)
    runs = [[xs[0], xs[0]]]
    for v in xs[1:]:
        if v - runs[-1][1] > gap:
            runs.append([v, v])
        else:
            runs[-1][1] = v
    return runs


def _merge_bridged(runs, bridge, gap):
    r = 0
    while r < len(runs) - 1:
        pts = sorted(b for b in bridge if runs[r][1] < b < runs[r + 1][0])
        chain = [runs[r][1]] + pts + [runs[r + 1][0]]
        if max(chain[k + 1] - chain[k] for k in range(len(chain) - 1)) <= gap:
            runs[r][1] = runs[r + 1][1]
            del runs[r + 1]
        else:
            r += 1
    return runs


def triple_points(x, phase, is_int, dx, layer=1.5, widen=2.5, gap=2.5):
    """Contact points on the floor y = 0 (fluid positions x^n): a list of dicts side, drop, l, g, p, p_wall,
    tangent, normal, left to right; contact points without l are left out."""
    return _triple_points_in(x, phase, is_int, dx, [p[1] for p in x], [p[0] for p in x], layer, widen, gap, None)


def _by_drop(contacts):
    drops = {}
    for c in contacts:
        drops.setdefault(c["drop"], []).append(c)
    return list(drops.values())


def dummy_typing(xw, contacts, theta_deg, reach, through_p):
    """Eq. 27 / Fig. 4 (D14 with through_p): the dummies' colours, 1 liquid, 0 gas."""
    th = math.radians(theta_deg)
    lines = []
    for c in contacts:
        pw, tau, nrm = list(c["p_wall"]), c["tangent"], c["normal"]
        if through_p:                                   # D14: the line through p meets the floor here
            shift = ((c["p"][0] - pw[0]) * nrm[0] + (c["p"][1] - pw[1]) * nrm[1]) / math.tan(th)
            pw = [pw[0] + shift * tau[0], 0.0]
        lines.append(dict(c, p_wall=pw))
    colour = [GAS] * len(xw)
    for cs in _by_drop(lines):
        for k, (wx, wy) in enumerate(xw):
            liquid = True
            for c in cs:
                tau, nrm, pw = c["tangent"], c["normal"], c["p_wall"]
                tx = math.cos(th) * -tau[0] + math.sin(th) * nrm[0]
                ty = math.cos(th) * -tau[1] + math.sin(th) * nrm[1]
                s = tx * (wy - pw[1]) - ty * (wx - pw[0])
                liquid = liquid and s * (tau[0] * nrm[1] - tau[1] * nrm[0]) > 0
            a = cs[0]["p_wall"]
            b = cs[1]["p_wall"] if len(cs) == 2 else a
            abx, aby = b[0] - a[0], b[1] - a[1]
            t = min(max(((wx - a[0]) * abx + (wy - a[1]) * aby) / max(abx * abx + aby * aby, 1e-300), 0.0), 1.0)
            dxw, dyw = wx - (a[0] + t * abx), wy - (a[1] + t * aby)
            if liquid and dxw * dxw + dyw * dyw < reach * reach:
                colour[k] = LIQUID
    return colour


# ---------------------------------------------------------------------------------------------------------------
# the measured-angle force (D20, D22), at x^{n+1}
def _principal_axis(pts, up):
    """Unit eigenvector of the largest eigenvalue of sum d d^T (pts centred), turned along `up`."""
    a = sum(p[0] * p[0] for p in pts)
    b = sum(p[0] * p[1] for p in pts)
    c = sum(p[1] * p[1] for p in pts)
    lam = 0.5 * (a + c) + math.sqrt(0.25 * (a - c) ** 2 + b * b)
    v1, v2 = (b, lam - a), (lam - c, b)
    vx, vy = v1 if math.hypot(*v1) >= math.hypot(*v2) else v2
    nv = math.hypot(vx, vy)
    vx, vy = vx / nv, vy / nv
    if vx * up[0] + vy * up[1] < 0:
        vx, vy = -vx, -vy
    return vx, vy


def _centred(pts, scale):
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    return [((p[0] - mx) / scale, (p[1] - my) / scale) for p in pts], (mx, my)


def pratt_signed_curvature(q, side):
    """Signed curvature (1/length of q, centred) of Pratt's circle through the points q (docstring)."""
    N = len(q)
    Mxx = sum(x * x for x, y in q) / N
    Myy = sum(y * y for x, y in q) / N
    Mxy = sum(x * y for x, y in q) / N
    Mxz = sum(x * (x * x + y * y) for x, y in q) / N
    Myz = sum(y * (x * x + y * y) for x, y in q) / N
    Mzz = sum((x * x + y * y) ** 2 for x, y in q) / N
    Mz = Mxx + Myy

    def det(eta):                      # det(M - eta B) of the centred data
        m = [[Mzz, Mxz, Myz, Mz + 2.0 * eta], [Mxz, Mxx - eta, Mxy, 0.0], [Myz, Mxy, Myy - eta, 0.0],
             [Mz + 2.0 * eta, 0.0, 0.0, 1.0]]
        return det4(m)
    eta = 0.0
    for _ in range(100):               # Newton from 0: the smallest non-negative root
        f = det(eta)
        step = max(1e-7 * abs(eta), 1e-12)
        d = (det(eta + step) - det(eta - step)) / (2.0 * step)
        new = eta - f / d
        if abs(new - eta) <= 1e-15 * max(abs(new), 1e-300):
            eta = new
            break
        eta = new
    dt = (Mxx - eta) * (Myy - eta) - Mxy * Mxy
    cx = ((Myy - eta) * Mxz - Mxy * Myz) / (2.0 * dt)
    cy = ((Mxx - eta) * Myz - Mxy * Mxz) / (2.0 * dt)
    k = 1.0 / math.sqrt(cx * cx + cy * cy + Mz + 2.0 * eta)
    tx, ty = _principal_axis(q, (0.0, 1.0))
    return k if side * (cx * -ty + cy * tx) > 0 else -k


def det4(m):
    """Determinant by Gaussian elimination with partial pivoting."""
    a = [row[:] for row in m]
    d = 1.0
    for c in range(4):
        p = max(range(c, 4), key=lambda r: abs(a[r][c]))
        if a[p][c] == 0.0:
            return 0.0
        if p != c:
            a[c], a[p] = a[p], a[c]
            d = -d
        d *= a[c][c]
        for r in range(c + 1, 4):
            f = a[r][c] / a[c][c]
            for k in range(c, 4):
                a[r][k] -= f * a[c][k]
    return d


def _circle(s, c2):
    """g(s) = (1 - sqrt(1 - K^2 s^2))/K with K = 2 c2, and g'(s); (nan, nan) beyond the circle's reach."""
    K = 2.0 * c2
    if K == 0.0:
        return 0.0, 0.0
    r2 = 1.0 - (K * s) ** 2
    if r2 < 0:
        return math.nan, math.nan
    r = math.sqrt(r2)
    return (1.0 - r) / K, (K * s / r if r > 0 else math.copysign(math.inf, K * s))


def _cumtrapz(u, f):
    c = [0.0]
    for k in range(1, len(u)):
        c.append(c[-1] + 0.5 * (f[k] + f[k - 1]) * (u[k] - u[k - 1]))
    return c


def young_laplace_curve(k0, kt, kn, grid):
    """D36: the curve through the origin along t with curvature k0 + kt s + kn w (docstring): the grid with 0
    inserted, (nodes, g, g') by the trapezoidal rule outwards from 0, two passes."""
    i0 = bisect.bisect_left(grid, 0.0)
    z = grid[:i0] + [0.0] + grid[i0:]
    up, dn = z[i0:], z[i0::-1]
    w_up, w_dn = [0.0] * len(up), [0.0] * len(dn)
    for _ in range(2):
        out = []
        for u, w in ((up, w_up), (dn, w_dn)):
            K = _cumtrapz(u, [k0 + kt * a + kn * b for a, b in zip(u, w)])
            dw, dead = [], False
            for Kk in K:
                dead = dead or not abs(Kk) < 1.0
                dw.append(math.nan if dead else Kk / math.sqrt(1.0 - Kk * Kk))
            out.append((_cumtrapz(u, dw), dw))
        (w_up, dw_up), (w_dn, dw_dn) = out
    return dn[::-1] + up[1:], w_dn[::-1] + w_up[1:], dw_dn[::-1] + dw_up[1:]


def arc_angle(pts, side, dx, kappa, dmin, dmax, at=None, G=None):
    """The angle (deg) of one side by the circle of curvature kappa with a fitted offset and slope (D22); with G
    (gravity, D36) kappa holds at the point `at` and the curve is the Young-Laplace one, k = side dx (kappa +
    G . (x - at))."""
    if len(pts) < 4:
        return math.nan
    q, (ox, oy) = _centred(pts, dx)
    q, (mx, my) = _centred(q, 1.0)                   # refsph centres twice (the second mean is ~0)
    tx, ty = _principal_axis(q, (0.0, 1.0))
    nx, ny = -ty, tx
    s = [a * tx + b * ty for a, b in q]
    w = [a * nx + b * ny for a, b in q]
    start, stop = min(s) - 3.0 * dmax / dx, max(s)
    step = (stop - start) / 999
    ss = [k * step + start for k in range(999)] + [stop]
    law = G is not None and (G[0] != 0.0 or G[1] != 0.0)
    if law:
        ax, ay = (at[0] - ox) / dx, (at[1] - oy) / dx
        k_m = kappa + (G[0] * (mx - ax) + G[1] * (my - ay)) * dx
        c2 = 0.5 * side * k_m * dx
        kt = side * dx * dx * (G[0] * tx + G[1] * ty)
        kn = side * dx * dx * (G[0] * nx + G[1] * ny)
        zz, gz, dgz = young_laplace_curve(2.0 * c2, kt, kn, ss)

        def curve(v):
            return _interp(v, zz, gz), _interp(v, zz, dgz)
    else:
        c2 = 0.5 * side * kappa * dx

        def curve(v):
            return _circle(v, c2)
    g = [curve(v)[0] for v in s]
    if not all(math.isfinite(v) for v in g):
        return math.nan
    v = [wi - gi for wi, gi in zip(w, g)]
    sm, vm = sum(s) / len(s), sum(v) / len(v)
    c1 = sum((a - sm) * (b - vm) for a, b in zip(s, v)) / sum((a - sm) ** 2 for a in s)
    c0 = vm - c1 * sm

    def y_at(si):                                     # height of the fitted curve at s (nan beyond its reach)
        gi = curve(si)[0]
        wi = c0 + c1 * si + gi
        return oy + dx * ((my + si * ty) + wi * ny)
    samples = [(si, y_at(si)) for si in ss]
    samples = [(si, yi) for si, yi in samples if math.isfinite(yi)]
    k = -1
    for j in range(len(samples) - 1):
        if samples[j][1] < 0 <= samples[j + 1][1]:
            k = j
    if k < 0:
        return math.nan
    (sa, ya), (sb, yb) = samples[k], samples[k + 1]
    s0 = sa + ya / (ya - yb) * (sb - sa)
    dw = c1 + curve(s0)[1]
    gx, gy = tx + dw * nx, ty + dw * ny
    if gy < 0:
        gx, gy = -gx, -gy
    return math.degrees(math.atan2(gy, -side * gx))


def measured_angles(pts, contacts, dx, dmin, dmax, kmax, margin=12.0, G=None):
    """The D22 angle at each contact point (nan where its drop has one contact point or too few points); G the
    curvature gradient (rho_l - rho_g) g / sigma of D36 (None without gravity)."""
    out = {}
    for cs in _by_drop(contacts):
        if len(cs) != 2:
            for c in cs:
                out[id(c)] = math.nan
            continue
        a, b = sorted(c["p_wall"][0] for c in cs)
        mid = 0.5 * (a + b)
        own = [p for p in pts if a - margin * dx < p[0] < b + margin * dx]
        for c in cs:
            side = c["side"]
            band = [p for p in own if dmin <= p[1] <= kmax and side * (p[0] - mid) > 0]
            if len(own) < 5 or len(band) < 5:
                out[id(c)] = math.nan
                continue
            q, centroid = _centred(band, dx)
            kappa = pratt_signed_curvature(q, side) / dx
            pts_a = [p for p in own if dmin <= p[1] <= dmax and side * (p[0] - mid) > 0]
            out[id(c)] = arc_angle(pts_a, side, dx, kappa, dmin, dmax, centroid, G)
    return [out[id(c)] for c in contacts]


def interface_points(x, phase, pairs, dx):
    """Midpoints of the fluid liquid-gas pairs closer than 1.5 dx."""
    pts = []
    for (i, j, rx, ry, r2, W, F) in pairs:
        if phase[j] in (GAS, LIQUID) and phase[i] != phase[j] and r2 < (1.5 * dx) ** 2:
            pts.append((x[i][0] - 0.5 * rx, x[i][1] - 0.5 * ry))
    return pts


def measured_angle_force(x, phase, has, gradC, V, contacts, thetas, r_v, sigma, theta_eq, nf):
    """D20: f_i = F |gradC_i| tau_w / sum_k |gradC_k| V_k over the liquid particles with normals within r_v of
    p', F = sigma (cos theta_eq - cos theta).  Returns (force per volume, count per particle)."""
    n = len(gradC)
    fa = [[0.0, 0.0] for _ in range(n)]
    count = [0] * n
    for c, th in zip(contacts, thetas):
        pw, tau = c["p_wall"], c["tangent"]
        idx = [i for i in range(nf) if phase[i] == LIQUID and has[i]
               and (x[i][0] - pw[0]) ** 2 + (x[i][1] - pw[1]) ** 2 < r_v * r_v]
        F = sigma * (math.cos(math.radians(theta_eq)) - math.cos(math.radians(th))) if math.isfinite(th) else 0.0
        w = {i: math.hypot(gradC[i][0], gradC[i][1]) for i in idx}
        norm = sum(w[i] * V[i] for i in idx)
        for i in idx:
            count[i] += 1
            if norm > 0 and F != 0.0:
                fa[i][0] += F * w[i] / norm * tau[0]
                fa[i][1] += F * w[i] / norm * tau[1]
    return fa, count


# ---------------------------------------------------------------------------------------------------------------
# the curved floor (section 4.3, Eqs. 28-30) and its contact line
def _linspace(a, b, m):
    """m points from a to b: k (b - a)/(m - 1) + a, the last one b (the rounding of numpy.linspace)."""
    step = (b - a) / (m - 1)
    out = [k * step + a for k in range(m)]
    out[-1] = b
    return out


def _interp(v, xp, fp):
    """Piecewise-linear interpolation of fp(xp) at v (xp increasing; the end values beyond the ends)."""
    if v <= xp[0]:
        return fp[0]
    if v >= xp[-1]:
        return fp[-1]
    j = bisect.bisect_right(xp, v) - 1
    if v == xp[j]:
        return fp[j]
    return (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]) * (v - xp[j]) + fp[j]


def _unit(vx, vy):
    m = math.sqrt(vx * vx + vy * vy)
    return vx / m, vy / m


def _arc(pts):
    """Cumulative arc length of a polyline."""
    arc = [0.0]
    for k in range(1, len(pts)):
        ax, ay = pts[k][0] - pts[k - 1][0], pts[k][1] - pts[k - 1][1]
        arc.append(arc[-1] + math.sqrt(ax * ax + ay * ay))
    return arc


class FloorCurve:
    """The sinusoidal floor of Eq. 28, y = b (1 - cos(2 pi (x - x_c)/L)), x_c = box_x/2, over [0, box_x], as
    the solver's walls sample it (module docstring of tests/loop_reference.py, 'curved floor'): the dense
    polyline, the surface points with their arc lengths and Eq. 29-30 tangents and normals, the projection
    on the surface-point polyline and the dummy layers hung from the dense polyline."""

    OVERSAMPLE = 64

    def __init__(self, b, L, box_x, dx):
        self.b, self.q, self.xc, self.box_x, self.dx = b, 2.0 * math.pi / L, 0.5 * box_x, box_x, dx
        m = int(math.ceil((box_x - 0.0) / dx)) * self.OVERSAMPLE + 1
        self.dense = [(x, self.f(x)) for x in _linspace(0.0, box_x, m)]
        self.dense_arc = _arc(self.dense)
        S = self.dense_arc[-1]
        n = max(2, int(round(S / dx)))
        self.arc = [(k + 0.5) * (S / n) for k in range(n)]
        xs = [self.dense[k][0] for k in range(m)]
        pts = []
        for s in self.arc:
            x = _interp(s, self.dense_arc, xs)
            pts.append((x, self.f(x)))              # exactly on the curve
        self.points = pts
        # Eq. 29-30 by central differences, ghost neighbours at the ends mirrored in x
        g0, g1 = 2 * pts[0][0] - pts[1][0], 2 * pts[-1][0] - pts[-2][0]
        ext = [(g0, self.f(g0))] + pts + [(g1, self.f(g1))]
        self.tangents, self.normals = [], []
        for k in range(1, len(ext) - 1):
            tx, ty = _unit(ext[k + 1][0] - ext[k - 1][0], ext[k + 1][1] - ext[k - 1][1])
            self.tangents.append((tx, ty))
            self.normals.append((-ty, tx))

    def f(self, x):
        return 0.0 + self.b * (1.0 - math.cos(self.q * (x - self.xc)))

    def project(self, pt):
        """The nearest point of the surface-point polyline: foot, arc length s, signed distance (> 0 in the
        fluid), tangent (left -> right) and normal (into the fluid) interpolated along the segment."""
        cp, n = self.points, len(self.points)
        k = min(range(n), key=lambda i: (pt[0] - cp[i][0]) ** 2 + (pt[1] - cp[i][1]) ** 2)
        best = None
        for a in (min(max(k - 1, 0), n - 2), min(max(k, 0), n - 2)):
            b = a + 1
            abx, aby = cp[b][0] - cp[a][0], cp[b][1] - cp[a][1]
            t = ((pt[0] - cp[a][0]) * abx + (pt[1] - cp[a][1]) * aby) / (abx * abx + aby * aby)
            lo = -math.inf if a == 0 else 0.0            # the end segments extend beyond the end points
            hi = math.inf if b == n - 1 else 1.0
            t = min(max(t, lo), hi)
            foot = (cp[a][0] + t * abx, cp[a][1] + t * aby)
            dist = math.sqrt((pt[0] - foot[0]) ** 2 + (pt[1] - foot[1]) ** 2)
            if best is None or dist < best[3]:
                best = (a, t, foot, dist)
        a, t, foot, dist = best
        b = a + 1
        s = self.arc[a] + t * (self.arc[b] - self.arc[a])
        tx, ty = _unit(self.tangents[a][0] * (1 - t) + self.tangents[b][0] * t,
                       self.tangents[a][1] * (1 - t) + self.tangents[b][1] * t)
        nx, ny = -ty, tx
        sign = -1.0 if (pt[0] - foot[0]) * nx + (pt[1] - foot[1]) * ny < 0 else 1.0
        return dict(foot=foot, s=s, distance=sign * dist, tangent=(tx, ty), normal=(nx, ny))

    def dummy_layers(self, layers):
        """The curve's dummies before the box's cut and thinning: per layer l = 1..layers the dense polyline
        offset by d = (l - 1/2) dx along its inward normal (normals by central differences of the dense
        points, one-sided at the ends), the pieces at distance >= d from the dense points (D15: a fold cut)
        resampled at round(length/dx) points uniformly along their own arc.  Returns [(x, y, s_foot, d)]."""
        dx, P = self.dx, self.dense
        m = len(P)
        nrm = []
        for k in range(m):
            if k == 0:
                gx, gy = P[1][0] - P[0][0], P[1][1] - P[0][1]
            elif k == m - 1:
                gx, gy = P[-1][0] - P[-2][0], P[-1][1] - P[-2][1]
            else:
                gx, gy = (P[k + 1][0] - P[k - 1][0]) / 2.0, (P[k + 1][1] - P[k - 1][1]) / 2.0
            tx, ty = _unit(gx, gy)
            nrm.append((-ty, tx))
        xs = [p[0] for p in P]
        out = []
        for layer in range(1, layers + 1):
            off = -(layer - 0.5) * dx
            d = abs(off)
            o = [(P[k][0] + off * nrm[k][0], P[k][1] + off * nrm[k][1]) for k in range(m)]
            keep = []
            for (ox, oy) in o:                    # the dense points within d of o lie within d of it in x
                lo, hi = bisect.bisect_left(xs, ox - d), bisect.bisect_right(xs, ox + d)
                near = min([math.sqrt((P[j][0] - ox) ** 2 + (P[j][1] - oy) ** 2) for j in range(lo, hi)],
                           default=math.inf)
                keep.append(near >= d - 1e-6 * dx)
            k = 0
            while k < m:
                if not keep[k]:
                    k += 1
                    continue
                a = k
                while k < m and keep[k]:
                    k += 1
                oo, whole = o[a:k], k - a == m
                arc_o = _arc(oo)
                n = int(round(arc_o[-1] / dx))
                if n < 1:
                    if whole or arc_o[-1] < 0.25 * dx:
                        continue
                    n = 1
                n = max(n, 2) if whole else n
                ox, oy, foot = [p[0] for p in oo], [p[1] for p in oo], self.dense_arc[a:k]
                for j in range(n):
                    so = (j + 0.5) * (arc_o[-1] / n)
                    out.append((_interp(so, arc_o, ox), _interp(so, arc_o, oy), _interp(so, arc_o, foot), d))
        return out


def curve_dummy_frames(curve, xw, layers, box_x, box_y, tol=1e-9):
    """(foot arc length, depth) of each dummy hung from the curve (nan, nan for the side walls and ceiling,
    the dummies with x < 0, x > box_x or y > box_y): those of the rebuilt curve dummy nearest to it, which must
    coincide with it within tol dx (a check that the layers are rebuilt as the solver built them; tol = 0.25
    only asks for an unambiguous match)."""
    built = curve.dummy_layers(layers)
    out = []
    for (wx, wy) in xw:
        if wx < 0 or wx > box_x or wy > box_y:
            out.append((math.nan, math.nan))
            continue
        e2, bx = min(((bx[0] - wx) ** 2 + (bx[1] - wy) ** 2, bx) for bx in built)
        if not e2 <= (tol * curve.dx) ** 2:
            raise ValueError(f"the dummy at ({wx!r}, {wy!r}) m is not a rebuilt curve dummy: the nearest is "
                             f"{math.sqrt(e2)!r} m away (tolerance {tol} dx)")
        out.append((bx[2], bx[3]))
    return out


def triple_points_curved(x, phase, is_int, dx, curve, layer=1.5, widen=2.5, gap=2.5):
    """Contact points on the curve: the flat rule in (s, signed distance) (module docstring); p' the foot of p
    on the curve, tau_w = side (the curve tangent there), n the normal there."""
    pr = [curve.project(p) for p in x]
    wd, s = [r["distance"] for r in pr], [r["s"] for r in pr]
    return _triple_points_in(x, phase, is_int, dx, wd, s, layer, widen, gap, curve)


def _triple_points_in(x, phase, is_int, dx, wd, s, layer, widen, gap, curve):
    first = [s[i] for i in range(len(x)) if phase[i] == LIQUID and wd[i] < layer * dx]
    if not first:
        return []
    bridge = [s[i] for i in range(len(x)) if phase[i] == LIQUID and wd[i] < widen * dx]
    runs = _merge_bridged(_runs(first, gap * dx), bridge, gap * dx)
    out = []
    for r, (lo, hi) in enumerate(runs):
        for side, end in ((LEFT, lo), (RIGHT, hi)):
            cand = [is_int[i] and (phase[i] == GAS or (lo - 0.5 * gap * dx <= s[i] <= hi + 0.5 * gap * dx
                                                        and side * (s[i] - end) >= -gap * dx))
                    for i in range(len(x))]
            l, g = _lowest_in(phase, cand, dx, side, wd, s, layer, widen)
            if l < 0:
                continue
            p = list(x[l]) if g < 0 else [0.5 * (x[l][0] + x[g][0]), 0.5 * (x[l][1] + x[g][1])]
            if curve is None:
                out.append(dict(side=side, drop=r, l=l, g=g, p=p, p_wall=[p[0], 0.0], tangent=[float(side), 0.0],
                                normal=[0.0, 1.0]))
            else:
                w = curve.project(p)
                out.append(dict(side=side, drop=r, l=l, g=g, p=p, p_wall=list(w["foot"]),
                                tangent=[side * w["tangent"][0], side * w["tangent"][1]], normal=list(w["normal"])))
    return out


def _lowest_in(phase, cand, dx, side, wd, s, layer=1.5, widen=2.5, lookback=2.0):
    """l and g of one contact point by wall distance wd and along-wall coordinate s (-1: none)."""
    def pick(ph, largest, bound=None):
        for depth in (layer, widen):
            best = -1
            for i in range(len(phase)):
                if not cand[i] or phase[i] != ph or not wd[i] < depth * dx:
                    continue
                v = side * s[i]
                if bound is not None and not v >= bound:
                    continue
                if best < 0 or (v > side * s[best] if largest else v < side * s[best]):
                    best = i
            if best >= 0:
                return best
        return -1
    l = pick(LIQUID, True)
    if l < 0:
        return -1, -1
    return l, pick(GAS, False, side * s[l] - lookback * dx)


def _liquid_side(px, py, c, th):
    """Eq. 27: (px, py) on the liquid side of the desired line through c's p_wall at theta' to its wall."""
    tau, nrm, pw = c["tangent"], c["normal"], c["p_wall"]
    tx = math.cos(th) * -tau[0] + math.sin(th) * nrm[0]
    ty = math.cos(th) * -tau[1] + math.sin(th) * nrm[1]
    s = tx * (py - pw[1]) - ty * (px - pw[0])
    return s * (tau[0] * nrm[1] - tau[1] * nrm[0]) > 0


def dummy_typing_curved(xw, frames, contacts, theta_deg, reach, through_p, curve):
    """Eq. 27 / Fig. 4 on the curve (D14 with through_p): the dummies' colours, 1 liquid, 0 gas."""
    th = math.radians(theta_deg)
    lines = []
    for c in contacts:
        if through_p:        # D14: p' + tau_w |p - p'| cot(theta'), projected back on the curve, its frame there
            pw, tau, nrm = c["p_wall"], c["tangent"], c["normal"]
            shift = ((c["p"][0] - pw[0]) * nrm[0] + (c["p"][1] - pw[1]) * nrm[1]) / math.tan(th)
            w = curve.project((pw[0] + shift * tau[0], pw[1] + shift * tau[1]))
            c = dict(c, p_wall=list(w["foot"]), tangent=[c["side"] * w["tangent"][0], c["side"] * w["tangent"][1]],
                     normal=list(w["normal"]))
        lines.append(c)
    colour = [GAS] * len(xw)
    for cs in _by_drop(lines):
        arcs = [curve.project(c["p_wall"])["s"] for c in cs]
        a_s, b_s = min(arcs), max(arcs)
        for k, (wx, wy) in enumerate(xw):
            fs, dep = frames[k]
            if math.isnan(fs):                        # side walls and ceiling: the line test on the position
                liquid = all(_liquid_side(wx, wy, c, th) for c in cs)
                a = cs[0]["p_wall"]
                b = cs[1]["p_wall"] if len(cs) == 2 else a
                abx, aby = b[0] - a[0], b[1] - a[1]
                t = min(max(((wx - a[0]) * abx + (wy - a[1]) * aby) / max(abx * abx + aby * aby, 1e-300), 0.0), 1.0)
                dxw, dyw = wx - (a[0] + t * abx), wy - (a[1] + t * aby)
                near = dxw * dxw + dyw * dyw < reach * reach
            else:                                     # curve dummies: placed in each contact point's unrolled frame
                liquid = True
                for c, s_p in zip(cs, arcs):
                    tc = (c["side"] * c["tangent"][0], c["side"] * c["tangent"][1])
                    ux = c["p_wall"][0] + (fs - s_p) * tc[0] - dep * c["normal"][0]
                    uy = c["p_wall"][1] + (fs - s_p) * tc[1] - dep * c["normal"][1]
                    liquid = liquid and _liquid_side(ux, uy, c, th)
                ds = max(a_s - fs, 0.0, fs - b_s)
                near = math.hypot(ds, dep) < reach
            if liquid and near:
                colour[k] = LIQUID
    return colour
