"""Cam–forearm contact of the wearable device of Ge et al. (§2.2.2), in pymunk.

Geometry (Ge et al. §2.2.2 and eq. 1). The paper gives the shapes in *dimensionless* units:
the forearm cross-section is the ellipse x²/a² + y²/b² = 1 (a = 20, b = 15); the cam is a
central circle plus parabolic lobes y = x²/(4p) − q (p = 3.3, q = 13.8). Its force model uses
millimetres: l₀ = 11 mm is both "the radius of the cam base circle" and the profile distance at
first contact (38°). We build:

- the **short-end lobe** as the convex region inside the parabola, from its vertex (distance q
  from the cam axis) to the point where the parabola comes closest to the axis,
  r_min = sqrt(4pq − 4p²) = 11.773 units, where its normal is radial. A base circle of exactly
  that radius meets the parabola *tangentially* there (a G1, kink-free profile);
- **scale** (ASSUMPTION, documented): l₀ = 11 mm is that base radius, so 1 unit =
  11 / 11.773 = 0.934 mm (``scale_mm = 0`` selects this). The paper's own arithmetic
  (32.37 N = sqrt(1+μ²) · 11.2 N/mm · (13.8 − 11) mm) takes the lobe tip at q = 13.8 mm with a
  base circle of 11 mm, but this parabola never comes closer than 11.773 units to its axis, so
  no base circle of 11 units can join it; with ``scale_mm = 1`` the lobe is closed by straight
  flanks tangent to an 11 mm circle (convex hull, a kink in the profile) — available for
  comparison;
- the **long end** (Ge et al. eq. 5, Fig. 17) as the mirrored parabola with its tip at
  L = 0.028 m, closed by flanks tangent to the base circle. It acts on the side of the arm
  through the strap (eq. 5, :func:`long_end_force`), not through the tissue contact;
- the **forearm** as a static convex polygon inscribed in the ellipse, resting on the base
  circle (zero preload: the base circle is tangent to the arm, Ge et al. eq. 2 "l₀ = radius of
  the cam base circle"); the cam's mounting angle is placed so that the short end first touches
  the arm at ``first_contact_deg`` = 38° (Ge et al. §2.2.2).

Contact (Ge et al. eq. 2–4): compliant soft tissue, never a rigid pymunk contact. The shapes
are pymunk *sensors* (no collision response) in a geometry space of their own; a
``space.shape_query`` of the short lobe against the forearm gives the penetration depth
δ = l_θ − l₀, the contact point and normal, and the penalty force F_N = k δ with k = E·A/L
(eq. 3). Coulomb friction μ F_N (μ = 0.25) opposes the cam surface's slip along the skin,
regularised over ``slip_velocity``; when sliding, |F| = sqrt(1 + μ²) F_N (eq. 4). The reaction
torque acts on the cam body, so the contact loads the motor: the normal part as the virtual work
of the penalty energy ½ k δ² (−k δ dδ/dα, dδ/dα from pymunk depths at α ± 2 mrad), the friction
part as μ F_N times the contact radius. Those queries are the definition
(:meth:`CamForearm.contact_live`); the envs step a :class:`ContactTable` built from them at
construction (cubic Hermite in the cam angle, conservative, tested against the live queries),
and the stepped space holds only the cam body on its pivot, which pymunk integrates.

Units: pymunk coordinates are in millimetres (chipmunk's collision tolerances are absolute, so
millimetre-sized numbers keep them negligible); forces in N, torques returned in N·m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pymunk
from pymunk._chipmunk_cffi import lib as _cp

from ..validation import ConfigError, param

# pymunk's C functions behind Body.angle, Body.angular_velocity, Body.torque and Space.step
_GET_ANGLE = _cp.cpBodyGetAngle
_GET_W = _cp.cpBodyGetAngularVelocity
_SET_W = _cp.cpBodySetAngularVelocity
_STEP = _cp.cpSpaceStep


@dataclass(frozen=True)
class LongEndParams:
    """Ge et al. eq. 5, F_t = k_t N η U / (L R), with the paper's printed numbers."""

    torque_constant: float = param(0.39, "N·m/A", 0.0, 100.0, "k_t (Ge et al. eq. 5)", lo_open=True)
    gear_ratio: float = param(20.0, "", 0.0, 1000.0, "N (Ge et al. eq. 5)", lo_open=True)
    efficiency: float = param(0.8, "", 0.0, 1.0, "η (Ge et al. eq. 5)", lo_open=True)
    lever: float = param(0.028, "m", 0.0, 1.0, "L, cam profile to centre (Ge et al. eq. 5)",
                         lo_open=True)
    resistance: float = param(20.0, "Ω", 0.0, 1e4, "R (Ge et al. eq. 5; eq. 6 prints 10 Ω)",
                              lo_open=True)


@dataclass(frozen=True)
class CamParams:
    """Cam, forearm and tissue parameters (the ``cam:`` section of ``ge_cam.yaml``)."""

    ellipse_a: float = param(20.0, "unit", 0.0, 1e3, "forearm semi-major axis (Ge et al. §2.2.2)",
                             lo_open=True)
    ellipse_b: float = param(15.0, "unit", 0.0, 1e3, "forearm semi-minor axis (Ge et al. §2.2.2)",
                             lo_open=True)
    parabola_p: float = param(3.3, "unit", 0.0, 1e3, "p of eq. 1", lo_open=True)
    parabola_q: float = param(13.8, "unit", 0.0, 1e3, "q of eq. 1 (vertex distance)",
                              lo_open=True)
    base_radius: float = param(0.011, "m", 0.0, 1.0, "l₀, base circle radius (Ge et al. eq. 2)",
                               lo_open=True)
    scale_mm: float = param(0.0, "mm/unit", 0.0, 100.0,
                            "geometry scale; 0 = tangent blend (base radius = r_min)")
    first_contact_deg: float = param(38.0, "deg", 0.0, 180.0, "Ge et al. §2.2.2")
    long_end_length: float = param(0.028, "m", 0.0, 1.0, "long-end tip radius (Ge et al. eq. 5 L)",
                                   lo_open=True)
    arc_points: int = param(121, "", 8, 5000, "polygon vertices on each parabolic arc")
    ellipse_points: int = param(360, "", 16, 20000,
                                "polygon vertices on the lower half of the forearm ellipse "
                                "(the side the cam touches; the upper half gets 16)")
    tissue_modulus: float = param(0.12e6, "Pa", 0.0, 1e9, "E (Ge et al. eq. 3)", lo_open=True)
    tissue_area: float = param(100e-6, "m²", 0.0, 1.0, "A (Ge et al. eq. 3)", lo_open=True)
    tissue_thickness: float = param(1.1e-3, "m", 0.0, 1.0, "L (Ge et al. eq. 3)", lo_open=True)
    stiffness_override: float = param(0.0, "N/m", 0.0, 1e9,
                                      "k if > 0 (e.g. the paper's printed 11.2e3), else E·A/L")
    friction: float = param(0.25, "", 0.0, 5.0, "μ cam–skin (Ge et al. eq. 4)")
    slip_velocity: float = param(1e-3, "m/s", 0.0, 1.0,
                                 "ASSUMPTION: Coulomb regularisation width", lo_open=True)
    nominal_load_torque: float = param(1.5e-3, "N·m", 0.0, 10.0,
                                       "τ_load,nom = 0.15 N·cm (Ge et al. §2.3)")
    long_end: LongEndParams = field(default_factory=LongEndParams)  # Ge et al. eq. 5

    def check(self, where: str) -> None:
        if self.ellipse_b > self.ellipse_a:
            raise ConfigError(f"{where}: ellipse_b: must be <= ellipse_a (major axis horizontal), "
                              f"got {self.ellipse_b:g} > {self.ellipse_a:g}")
        if self.parabola_q <= 2.0 * self.parabola_p:
            raise ConfigError(f"{where}: parabola_q: must exceed 2 parabola_p = "
                              f"{2 * self.parabola_p:g} (lobe needs a closest point), "
                              f"got {self.parabola_q:g}")
        s = self.scale
        if s * self.r_min_units < self.base_radius * 1e3 * (1.0 - 1e-9):
            raise ConfigError(f"{where}: scale_mm: the lobe would cut into the base circle; "
                              f"need scale_mm >= {self.base_radius * 1e3 / self.r_min_units:.4f}, "
                              f"got {s:g}")
        if self.long_end_length * 1e3 <= self.base_radius * 1e3:
            raise ConfigError(f"{where}: long_end_length: must exceed base_radius")

    @property
    def r_min_units(self) -> float:
        """Closest distance of the parabola to its axis origin, sqrt(4pq − 4p²) [unit]."""
        p, q = self.parabola_p, self.parabola_q
        return math.sqrt(4.0 * p * q - 4.0 * p * p)

    @property
    def scale(self) -> float:
        """Millimetres per dimensionless unit."""
        return self.scale_mm if self.scale_mm > 0 else self.base_radius * 1e3 / self.r_min_units

    @property
    def stiffness(self) -> float:
        """Tissue stiffness k [N/m]: E·A/L = 10.9 N/mm (Ge et al. eq. 3; the paper prints 11.2)."""
        if self.stiffness_override > 0:
            return self.stiffness_override
        return self.tissue_modulus * self.tissue_area / self.tissue_thickness


def build_cam_params(mapping, where: str) -> CamParams:
    """Validate a ``cam:`` mapping (with its nested ``long_end:``) into :class:`CamParams`."""
    from ..validation import build

    return build(CamParams, mapping or {}, where)


def load_cam_params(preset_name: str = "ge_cam") -> CamParams:
    """The ``cam:`` section of a device preset YAML, validated."""
    from ..presets import load_raw

    raw = load_raw(preset_name)
    if not raw.get("cam") and preset_name != "ge_cam":  # no cam on this device: Ge et al.'s
        return load_cam_params("ge_cam")
    return build_cam_params(raw.get("cam"), f"configs/devices/{preset_name}.yaml: cam")


def long_end_force(voltage: float, p: LongEndParams) -> float:
    """Long-end lateral force [N] for an effective voltage U [V], Ge et al. eq. 5."""
    return p.torque_constant * p.gear_ratio * p.efficiency * voltage / (p.lever * p.resistance)


def _lobe_vertices(p: float, q: float, scale: float, r_base: float, n: int,
                   sign: float) -> list[tuple[float, float]]:
    """Convex lobe [mm]: parabolic arc y = sign (x²/(4p) − q) from the vertex to the points
    closest to the axis, plus (if outside the base circle) the tangent points on that circle."""
    xm = math.sqrt(4.0 * p * (q - 2.0 * p))  # closest point: y = -(q - 2p), x = ±xm
    pts = [(x * scale, sign * (x * x / (4.0 * p) - q) * scale) for x in np.linspace(-xm, xm, n)]
    ex, ey = pts[-1]
    d = math.hypot(ex, ey)
    if d > r_base * (1.0 + 1e-9):  # flanks from the arc ends tangent to the base circle
        ang = math.atan2(ey, ex)
        g = math.acos(r_base / d) * (-sign)
        tx, ty = r_base * math.cos(ang + g), r_base * math.sin(ang + g)
        pts.append((tx, ty))
        pts.insert(0, (-tx, ty))
    return pts


class CamForearm:
    """pymunk spaces: the cam body on a pivot (dynamic, stepped) and the cam and forearm shapes
    (geometry, queried).

    The cam angle ``alpha`` [rad] is the servo angle; ``alpha = 0`` is the mounting orientation
    fixed by the first contact at ``first_contact_deg``. Positive alpha turns the short end into
    the arm.

    ``space`` holds the dynamic ``body`` and its pivot only: pymunk integrates the cam, and with
    no shapes its step does no collision detection (the contact is a compliant penalty, never a
    pymunk collision). The shapes live in ``geometry_space`` on a kinematic copy of the body that
    :meth:`query_at_body_angle` poses at any angle: the live pymunk queries that define the
    contact. With ``contact_table`` (default) :meth:`contact` evaluates a
    :class:`ContactTable` built from those queries at construction instead (see there).
    """

    def __init__(self, p: CamParams, inertia: float = 4e-4, contact_table: bool = True):
        self.p = p
        s = p.scale
        self.r_base = p.base_radius * 1e3  # mm
        self.k = p.stiffness * 1e-3        # N/mm
        self.mu = p.friction
        space = pymunk.Space()
        space.iterations = 1
        body = pymunk.Body(1.0, inertia)
        space.add(body, pymunk.PivotJoint(space.static_body, body, (0.0, 0.0)))
        self.space, self.body = space, body
        geo = pymunk.Space()
        self._pose = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.short_lobe = pymunk.Poly(self._pose, _lobe_vertices(
            p.parabola_p, p.parabola_q, s, self.r_base, p.arc_points, 1.0))
        q_long = p.long_end_length * 1e3 / s
        self.long_lobe = pymunk.Poly(self._pose, _lobe_vertices(p.parabola_p, q_long, s,
                                                                self.r_base, p.arc_points, -1.0))
        self.base_circle = pymunk.Circle(self._pose, self.r_base)
        cam_filter = pymunk.ShapeFilter(categories=0b01, mask=0b10)  # cam shapes see the arm only
        for sh in (self.short_lobe, self.long_lobe, self.base_circle):
            sh.sensor = True
            sh.filter = cam_filter
        a_mm, b_mm = p.ellipse_a * s, p.ellipse_b * s
        self.forearm_center = (0.0, self.r_base + b_mm)
        t = np.concatenate([np.linspace(math.pi, 2.0 * math.pi, p.ellipse_points,
                                        endpoint=False), np.linspace(0.0, math.pi, 16,
                                                                     endpoint=False)])
        self.forearm = pymunk.Poly(geo.static_body, [
            (a_mm * math.cos(u), self.forearm_center[1] + b_mm * math.sin(u)) for u in t])
        self.forearm.sensor = True
        self.forearm.filter = pymunk.ShapeFilter(categories=0b10, mask=0b01)
        geo.add(self._pose, self.short_lobe, self.long_lobe, self.base_circle, self.forearm)
        self.geometry_space = geo
        self.fd_step = 2e-3  # [rad] central difference of the depth (virtual work)
        self.tip_mm = p.parabola_q * s
        self.offset = 0.0
        self.offset = self._mounting_offset()
        lo, hi = self._contact_window()
        self.window = (lo, hi)
        self.table = ContactTable.of(self) if contact_table else None

    # ---------------------------------------------------------------- geometry
    def set_angle(self, alpha: float) -> None:
        """Place the cam at servo angle alpha [rad] (static evaluation)."""
        self.body.angle = alpha + self.offset
        self.body.angular_velocity = 0.0

    def query_at_body_angle(self, beta: float) -> tuple[float, float, float, float, float]:
        """Deepest penetration of the short end into the forearm with the cam body at angle beta
        [rad], a pymunk ``shape_query``: (depth [mm], contact x, y [mm] w.r.t. the cam axis,
        normal nx, ny pointing into the arm); (0, 0, 0, 0, 1) without contact."""
        self._pose.angle = beta
        self.geometry_space.reindex_shapes_for_body(self._pose)
        best = (0.0, 0.0, 0.0, 0.0, 1.0)
        for info in self.geometry_space.shape_query(self.short_lobe):
            if info.shape is not self.forearm:
                continue
            cps = info.contact_point_set
            for c in cps.points:
                d = -c.distance
                if d > best[0]:
                    best = (d, 0.5 * (c.point_a.x + c.point_b.x), 0.5 * (c.point_a.y + c.point_b.y),
                            cps.normal.x, cps.normal.y)
        return best

    def query(self) -> tuple[float, float, float, float, float]:
        """:meth:`query_at_body_angle` at the pose of the dynamic body (``body.angle``)."""
        return self.query_at_body_angle(self.body.angle)

    def depth_at_body_angle(self, beta: float) -> float:
        """Penetration [mm] of the short end with the cam body at angle beta [rad]."""
        return self.query_at_body_angle(beta)[0]

    def depth(self, alpha: float) -> float:
        """Penetration l_θ − l₀ [mm] of the short end at servo angle alpha [rad]."""
        return self.depth_at_body_angle(alpha + self.offset)

    def _mounting_offset(self) -> float:
        """Body angle at alpha = 0 such that first contact happens at ``first_contact_deg``:
        bisection on the body angle where the short lobe starts to penetrate (CCW rotation)."""
        # body angle beta puts the short tip (body -y) at world angle beta - pi/2; the tip faces
        # the arm (+y) at beta = pi. Sweep from beta = pi/2 (tip along +x, clear) up to pi.
        lo, hi = 0.5 * math.pi, math.pi

        def touching(beta: float) -> bool:
            return self.depth_at_body_angle(beta) > 1e-9

        if touching(lo):
            raise ConfigError("cam: the short end touches the arm with its tip horizontal; "
                              "geometry out of range")
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if touching(mid):
                hi = mid
            else:
                lo = mid
        return hi - math.radians(self.p.first_contact_deg)

    def _contact_window(self) -> tuple[float, float]:
        """Servo-angle interval [rad] outside which the short end cannot touch (with margin)."""
        a0 = math.radians(self.p.first_contact_deg)
        peak = math.pi - self.offset  # tip facing the arm
        return a0 - 0.02, 2.0 * peak - a0 + 0.02

    @property
    def peak_angle(self) -> float:
        """Servo angle [rad] at which the short-end tip faces the arm (maximum penetration)."""
        return math.pi - self.offset

    def static_force(self, alpha: float, sliding: bool = True) -> float:
        """Quasi-static contact force magnitude [N] at servo angle alpha: k δ (eq. 2), times
        sqrt(1 + μ²) with fully developed sliding friction (eq. 4); δ from the live query."""
        fn = self.k * self.depth(alpha)
        return fn * math.sqrt(1.0 + self.mu * self.mu) if sliding else fn

    def force_curve(self, alphas, sliding: bool = True) -> np.ndarray:
        return np.array([self.static_force(float(a), sliding) for a in alphas])

    # ----------------------------------------------------------------- dynamics
    def contact(self, alpha: float, omega: float, slip_velocity: float):
        """Contact at servo angle alpha [rad] turning at omega [rad/s]: from the table if there
        is one (:class:`ContactTable`), else :meth:`contact_live`. Same return values."""
        table = self.table
        if table is None:
            return self.contact_live(alpha, omega, slip_velocity)
        x = (alpha - table.lo) % _TWO_PI
        if not x <= table.width:  # short end away from the arm (any turn), or a NaN angle
            return 0.0, 0.0, 0.0, 0.0, 0.0
        u = x * table.inv_dx
        i = int(u)
        if i >= table.n:
            i = table.n - 1
        t = u - i
        c0, c1, c2, c3, l0, dl, nx0, dnx, ny0, dny = table.rows[i]
        d = c0 + t * (c1 + t * (c2 + t * c3))
        if d <= 0.0:
            return 0.0, 0.0, 0.0, 0.0, 0.0
        ddelta = (c1 + t * (2.0 * c2 + 3.0 * t * c3)) * table.inv_dx
        lever_f = l0 + t * dl
        nx = nx0 + t * dnx
        ny = ny0 + t * dny
        fn = self.k * d
        ff = self.mu * fn * math.tanh(omega * lever_f * 1e-3 / slip_velocity)
        tau = (-fn * ddelta - ff * lever_f) * 1e-3
        return tau, fn, fn * nx - ff * ny, fn * ny + ff * nx, d

    def contact_live(self, alpha: float, omega: float, slip_velocity: float):
        """Contact at servo angle alpha [rad] from live pymunk queries (the definition).

        Returns (torque on the cam [N·m], normal force [N], force on the arm fx, fy [N], depth
        [mm]). The normal force is the penalty F_N = k δ; its torque on the cam is the virtual
        work of the penalty energy ½ k δ², τ_N = −k δ dδ/dα, with dδ/dα a central difference of
        pymunk depths (the depth of polygons is smooth in α, whereas their contact point jumps
        from vertex to vertex: ~7 % torque steps for c × n with 121 + 720 vertices). Friction
        μ F_N tanh(v_t / slip_velocity) acts along the skin against the slip v_t = ω (c·n) of
        the cam surface; its lever c·n (≈ the contact radius) is insensitive to the facets."""
        lo, hi = self.window
        if (alpha - lo) % _TWO_PI > hi - lo:  # short end away from the arm (any turn)
            return 0.0, 0.0, 0.0, 0.0, 0.0
        beta, h = alpha + self.offset, self.fd_step
        d, cx, cy, nx, ny = self.query_at_body_angle(beta)
        if d <= 0.0:
            return 0.0, 0.0, 0.0, 0.0, 0.0
        fn = self.k * d
        ddelta = (self.depth_at_body_angle(beta + h) - self.depth_at_body_angle(beta - h)) / (2 * h)
        lever_f = cx * nx + cy * ny  # c × t with t = (−ny, nx) [mm]
        ff = self.mu * fn * math.tanh(omega * lever_f * 1e-3 / slip_velocity)
        tau = (-fn * ddelta - ff * lever_f) * 1e-3  # on the cam [N·m]
        fx = fn * nx - ff * ny  # on the arm: normal push + friction dragged along the slip
        fy = fn * ny + ff * nx
        return tau, fn, fx, fy, d

    def stiffness_at(self, alpha: float, h: float = 1e-2) -> float:
        """Linearised contact stiffness k_θ = −dτ_N/dα [N·m/rad] of the normal force (the k_θ
        of Ge et al. eq. 7 is this, evaluated at the operating point; zero in free space)."""
        def tau(a):
            self.set_angle(a)
            return self.contact(a, 0.0, 1.0)[0]
        return -(tau(alpha + h) - tau(alpha - h)) / (2.0 * h)


_TWO_PI = 2.0 * math.pi
_TABLES: dict = {}  # CamParams -> ContactTable (the geometry depends on the parameters only)


class ContactTable:
    """The short end's contact against the servo angle, tabulated from live pymunk queries.

    pymunk depths every ``fd_step`` / 4 = 0.5 mrad across the contact window
    (``CamForearm.window``, ± ``fd_step`` beyond) give, at nodes every ``dx`` = 1 mrad:

    - the live path's dδ/dα, the central difference (δ(α + h) − δ(α − h)) / 2h, h = ``fd_step``;
    - the depth that this is the exact derivative of, the mean depth over [α − h, α + h]
      (Simpson's rule on the samples). It differs from the pointwise depth by < 1e-4 mm (the
      depth of polygons has kinks where the deepest feature changes facet; the mean smooths
      them over ± h as the live central difference does);
    - the friction lever c·n [mm] and the normal (nx, ny) of the query at the node.

    Between nodes the depth is the cubic Hermite interpolant of (δ, dδ/dα) and the normal-force
    torque −k δ dδ/dα uses that interpolant's exact derivative: the torque is the derivative of
    the interpolated energy ½ k max(δ, 0)², so the tabulated contact is conservative (no energy
    gain from the table). Lever and normal are interpolated linearly; a node without contact
    repeats the nearest contact node's. Built once per :class:`CamParams` and shared.
    """

    SAMPLES_PER_STEP = 4  # depth samples per fd_step
    SAMPLES_PER_NODE = 2  # nodes every 2 samples: dx = fd_step / 2

    def __init__(self, cam: CamForearm):
        lo, hi = cam.window
        m, every = self.SAMPLES_PER_STEP, self.SAMPLES_PER_NODE
        h = cam.fd_step
        q = h / m                                   # sample spacing [rad]
        dx = q * every                              # node spacing [rad]
        n = math.ceil((hi - lo) / dx - 1e-9)        # intervals; the last node lies at or past hi
        j = np.arange(-m, n * every + 1 + m)        # samples from lo - h to the last node + h
        rows = np.array([cam.query_at_body_angle(lo + cam.offset + q * float(i)) for i in j])
        dall = rows[:, 0]
        slope = (dall[2 * m:] - dall[:-2 * m]) / (2.0 * h)  # [mm/rad] at the samples
        w = np.ones(2 * m + 1)
        w[1:-1:2], w[2:-1:2] = 4.0, 2.0
        mean = np.convolve(dall, w * (q / 3.0) / (2.0 * h), mode="valid")  # [mm] (symmetric w)
        at = slice(0, None, every)                  # the nodes among the samples
        d, slope = mean[at], slope[at]
        node_rows = rows[m:-m][at]
        lever = node_rows[:, 1] * node_rows[:, 3] + node_rows[:, 2] * node_rows[:, 4]
        nx, ny = node_rows[:, 3], node_rows[:, 4]
        touch = np.nonzero(node_rows[:, 0] > 0.0)[0]
        if touch.size:  # no-contact nodes take the nearest contact node's lever and normal
            idx = np.arange(n + 1)
            pos = np.searchsorted(touch, idx)
            right = touch[np.minimum(pos, touch.size - 1)]
            left = touch[np.maximum(pos - 1, 0)]
            near = np.where(np.abs(left - idx) <= np.abs(right - idx), left, right)
            lever, nx, ny = lever[near], nx[near], ny[near]
        s = slope * dx  # slopes per interval length
        d0, d1, s0, s1 = d[:-1], d[1:], s[:-1], s[1:]
        c2 = 3.0 * (d1 - d0) - 2.0 * s0 - s1
        c3 = 2.0 * (d0 - d1) + s0 + s1
        cols = (d0, s0, c2, c3, lever[:-1], np.diff(lever), nx[:-1], np.diff(nx), ny[:-1],
                np.diff(ny))
        self.rows = [tuple(r) for r in np.stack(cols, axis=1).tolist()]
        self.lo, self.dx, self.inv_dx, self.n = lo, dx, 1.0 / dx, n
        self.width = hi - lo
        self.depth_nodes, self.slope_nodes = d, slope  # [mm], [mm/rad] at lo + i dx
        self.lever_nodes, self.normal_nodes = lever, np.stack([nx, ny], axis=1)

    @classmethod
    def of(cls, cam: CamForearm) -> ContactTable:
        """The table of ``cam``'s parameters (built on first use)."""
        key = (cam.p, cam.fd_step)
        table = _TABLES.get(key)
        if table is None:
            table = _TABLES[key] = cls(cam)
        return table


class CamDevice:
    """The wearable device: SG90 DC servo motor (voltage drive, Ge et al. eq. 6-8) turning the cam
    against the forearm, optionally a brake on the cam shaft (hybrid variant, not in the paper),
    with the preset's sensors; ``tick(brake_cmd, voltage)`` once per control tick.

    Output-shaft dynamics (Ge et al. eq. 7 with the contact as the load): J α̈ = τ_motor + τ_contact
    − B α̇ − τ_load + τ_brake, integrated by pymunk over ``substeps`` per tick; the motor's
    armature (eq. 6) is :class:`~hapticgym.envs.device.motor.DCMotor`, the brake
    :class:`~hapticgym.envs.device.brake.Brake` (Karnopp stick on the shaft).
    ``contact_table=False`` evaluates the contact from live pymunk queries instead of the
    :class:`ContactTable` (the reference the table is tested against; ~20x slower).
    """

    def __init__(self, preset, cam: CamParams, brake: bool = False, contact: bool = True,
                 load_torque: float = 0.0, substeps: int | None = None,
                 contact_table: bool = True):
        from .brake import Brake
        from .motor import DCMotor
        from .sensors import Sensors

        if preset.motor.drive != "voltage":
            raise ConfigError(f"preset {preset.name}: motor.drive: the cam device needs "
                              f"'voltage', got {preset.motor.drive!r}")
        self.preset, self.cam = preset, cam
        self.dt = preset.dt
        self.substeps = substeps or preset.substeps
        self.h = self.dt / self.substeps
        self.geom = CamForearm(cam, preset.mechanics.inertia, contact_table=contact_table)
        self.motor = DCMotor(preset.motor)
        self.brake = Brake(preset.brake, self.dt) if brake else None
        self.sensors = Sensors(preset.sensors, self.dt)
        mech = preset.mechanics
        self.damping = mech.viscous_damping if "viscous_damping" in mech.effects else 0.0
        self.contact_on = contact
        self.load_torque = load_torque
        self.reset(0.0, np.random.default_rng(0))

    def reset(self, alpha: float, rng: np.random.Generator) -> None:
        g = self.geom
        g.set_angle(alpha)
        g.body.velocity = (0.0, 0.0)
        g.body.position = (0.0, 0.0)
        self.motor.reset()
        if self.brake is not None:
            self.brake.reset()
            self.brake.set_angle(alpha)
        self.sensors.reset(alpha, rng)
        self.t = 0.0
        self.force = 0.0         # contact force magnitude on the arm [N]
        self.normal_force = 0.0  # F_N [N]
        self.depth = 0.0         # l_θ − l₀ [mm]
        self.tau_contact = self.tau_motor = self.tau_brake = 0.0
        self.motor_electrical = 0.0  # ∫ v i dt [J]
        self.motor_copper = 0.0      # ∫ R i² dt [J]
        self.brake_copper = 0.0      # ∫ R_coil i² dt [J]
        self.peak_current = 0.0
        if self.contact_on:
            self._contact(alpha, 0.0)

    @property
    def alpha(self) -> float:
        """Servo angle [rad]."""
        return _GET_ANGLE(self.geom.body._body) - self.geom.offset

    @property
    def omega(self) -> float:
        """Servo angular velocity [rad/s]."""
        return _GET_W(self.geom.body._body)

    def _contact(self, alpha: float, omega: float) -> float:
        tau, fn, fx, fy, d = self.geom.contact(alpha, omega, self.cam.slip_velocity)
        self.normal_force, self.depth = fn, d
        self.force = math.hypot(fx, fy)
        self.tau_contact = tau
        return tau

    def tick(self, brake_cmd: float, voltage: float) -> None:
        """One control tick: latch the commands (zero-order hold), integrate the substeps.

        Each substep is velocity Verlet, as in :meth:`HybridDevice.tick`: a half kick with the
        torques at the substep's start, pymunk drifting the cam angle with the half-step
        velocity, then a half kick with the contact evaluated at the new angle (its friction at
        the held velocity). Motor, load and viscous torques are held over the substep; a brake's
        Karnopp stick is resolved in each half kick. The body and space are read and written
        through pymunk's C functions (the calls behind ``Body.angle``,
        ``Body.angular_velocity`` and ``Space.step``, minus their Python wrappers)."""
        motor, brake = self.motor, self.brake
        motor.command(voltage)
        if brake is not None:
            brake.command(brake_cmd)
        geom = self.geom
        body, space = geom.body._body, geom.space._space
        J = geom.body.moment
        h = self.h
        hh = 0.5 * h
        kr = hh / J
        J_hh = J / hh
        b = self.damping
        load = self.load_torque
        R = motor.p.resistance
        rc = brake.p.coil_resistance if brake is not None else 0.0
        off = geom.offset
        contact = geom.contact if self.contact_on else None
        slip = self.cam.slip_velocity
        e_el = e_cu = e_bc = 0.0
        peak = self.peak_current
        sm = sb = 0.0
        plain = brake is not None and not (brake.has_dahl or brake.has_backlash)
        th = _GET_ANGLE(body) - off
        w = _GET_W(body)
        for _ in range(self.substeps):
            tau_m = motor.torque(h, w, th)
            held = tau_m - b * w - load
            tau_other = held + (contact(th, w, slip)[0] if contact is not None else 0.0)
            tau_b = 0.0
            stuck = False
            if brake is not None:
                brake.update_electrical(h)
                if plain:  # Karnopp without backlash, inlined (Brake.rotor_torque's rule)
                    cap = brake.capacity
                    tau_b = -(tau_other + w * J_hh)
                    stuck = -cap <= tau_b <= cap
                    if not stuck:
                        tau_b = -cap if w + tau_other * kr > 0 else cap
                else:
                    tau_b = brake.rotor_torque(th, w, tau_other, J, hh, h)
                    stuck = brake.stuck
                ic = brake.current
                e_bc += rc * ic * ic * h
            w1 = 0.0 if stuck else w + kr * (tau_other + tau_b)
            sb += tau_b
            _SET_W(body, w1)
            _STEP(space, h)  # drift
            th = _GET_ANGLE(body) - off
            tau_other = held + (contact(th, w, slip)[0] if contact is not None else 0.0)
            if brake is not None:
                if plain:
                    tau_b = -(tau_other + w1 * J_hh)
                    stuck = -cap <= tau_b <= cap
                    if not stuck:
                        tau_b = -cap if w1 + tau_other * kr > 0 else cap
                else:
                    tau_b = brake.rotor_torque(th, w1, tau_other, J, hh, 0.0)
                    stuck = brake.stuck
                w = 0.0 if stuck else w1 + kr * (tau_other + tau_b)
            else:
                w = w1 + kr * tau_other
            sb += tau_b
            sm += tau_m
            i = motor.current
            e_el += motor.voltage * i * h
            e_cu += R * i * i * h
            if abs(i) > peak:
                peak = abs(i)
        _SET_W(body, w)
        if plain:  # the state Brake.rotor_torque would have left
            brake.friction, brake.stuck = -tau_b, stuck
        n = self.substeps
        self.tau_motor, self.tau_brake = sm / n, sb / (2 * n)
        self.peak_current = peak
        if contact is not None:
            self._contact(th, w)
        self.motor_electrical += e_el
        self.motor_copper += e_cu
        self.brake_copper += e_bc
        self.t += self.dt
        self.sensors.measure(th, self.tau_brake, 0.0)
