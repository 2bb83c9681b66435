"""The controller's formation laws and its row function: one robot's step (spec §2, §5).

The turn-rate estimate (``_estimate_turn_rate``), the ring tests from a robot's own view
(``_ring_closed``, ``_closing``), the ring members' gaps (``_member_gaps``), the formation
velocity with the prey's turn fed forward (``_formation_velocity``) and ``_paper_row``, which
runs tracking, avoidance (``guidance_avoid.py``) and formation for one view up to the last
safety layer. Why compiled and in which order: ``guidance_rows.py``.
"""

from __future__ import annotations

import math

from numba import njit

from . import _cache  # noqa: F401  (before any @njit(cache=True): see its docstring)
from .guidance_avoid import (
    _formation_obstacle_safety,
    _paper_avoidance,
    _robust_avoidance,
    obstacle_deflection_row,
)
from .guidance_params import (
    AVOID_PAPER,
    AVOID_ROBUST,
    CLOSING_GAP_MARGIN,
    JOIN_TARGET,
    MODE_AVOIDANCE,
    MODE_FORMATION,
    MODE_JOINING,
    MODE_OBSTACLE,
    MODE_TRACKING,
    MOVING_SPEED,
    PRM_AVOID_RANGE,
    PRM_CLOSE_ALL,
    PRM_CLOSING,
    PRM_D,
    PRM_DT,
    PRM_JOIN_REACH,
    PRM_KPHI,
    PRM_KR,
    PRM_L0,
    PRM_MARGIN,
    PRM_OBSTACLE_ARCS,
    PRM_OBSTACLE_RANGE,
    PRM_PREY_R,
    PRM_PREY_TURN,
    PRM_RING_HALF,
    PRM_TRAP_RING,
    PRM_VI,
    TIE_TOL,
    TRACK_COLLISION_COURSE,
    TRACK_PURE,
    TRAP_FACTOR,
    TURN_ITERATIONS,
)
from .util import INF, PI, TWO_PI, _clip, _mod_two_pi, _norm, _wrap


# -- formation (spec §5) with the prey's turn fed forward ----------------------------------------
@njit(cache=True, inline="always")
def _sinc(x):
    """np.sinc(x) = sin(πx)/(πx), the same formula (1 at x = 0, where NumPy divides sin(ε)/ε)."""
    y = PI * x
    return math.sin(y) / y if y != 0 else 1.0


@njit(cache=True, inline="always")
def _estimate_turn_rate(speed, prx, pry, pvx, pvy, m_aspect, m_rate, m_seen, prm, los):
    """guidance.estimate_prey_turn_rate for one view: the prey's turn rate over the last step
    (rad/s, clipped to ±prey_turn_rate; 0 without a previous view of a moving prey) from the
    frame-invariant aspect ψ of the last view (``m_aspect``); ``los`` = atan2(pry, prx) rad,
    the line of sight (the caller's: the tracking laws use it too). Returns (rate, ψ now,
    seen)."""
    dt = prm[PRM_DT]
    vp = _norm(pvx, pvy)
    moving = vp > MOVING_SPEED
    heading = math.atan2(pvy, pvx)
    aspect = _wrap(heading - los)
    rate = 0.0
    if moving and m_seen > 0:  # otherwise there is no rate to estimate
        own_x = speed * dt
        phi = m_rate * dt
        for _ in range(TURN_ITERATIONS):
            half = 0.5 * phi
            c = vp * dt * _sinc(half / PI)
            a = heading - half
            chx, chy = c * math.cos(a), c * math.sin(a)
            # rel − chord + (v·dt, 0): "+ 0.0" as NumPy adds the zero y component (−0 → +0).
            phi = _wrap(heading - math.atan2((pry - chy) + 0.0, (prx - chx) + own_x) - m_aspect)
        limit = prm[PRM_PREY_TURN]
        rate = _clip(phi / dt, -limit, limit)
    return rate, aspect if moving else 0.0, 1 if moving else 0


@njit(cache=True, inline="always")
def _ring_closed(in_form, prx, pry, rel, oinf, bear):
    """guidance.ring_closed for one view: every robot in formation and every angular gap
    between the robots' bearings around the prey below π − CLOSING_GAP_MARGIN (N ≥ 3; with
    fewer robots, in formation suffices). ``bear`` (J + 1,) scratch."""
    if not in_form:
        return False
    nj = rel.shape[0]
    for j in range(nj):
        if not oinf[j]:
            return False
    if nj + 1 < 3:
        return True
    bear[0] = math.atan2(-pry, -prx)
    for j in range(nj):
        bear[j + 1] = math.atan2(rel[j, 1] - pry, rel[j, 0] - prx)
    for i in range(1, nj + 1):  # insertion sort: a handful of bearings
        x, k = bear[i], i - 1
        while k >= 0 and bear[k] > x:
            bear[k + 1] = bear[k]
            k -= 1
        bear[k + 1] = x
    widest = (bear[0] + TWO_PI) - bear[nj]
    for i in range(nj):
        widest = max(widest, bear[i + 1] - bear[i])
    return widest < PI - CLOSING_GAP_MARGIN


@njit(cache=True, inline="always")
def _closing(in_form, prx, pry, rel, oinf, olow, prm, bear):
    """guidance.closing_robots for one view: under capture='contact', the ring holds the prey
    and this robot closes (all do if N robots fit around the prey at contact range, else the
    one of lowest index: no other robot has a lower one)."""
    if prm[PRM_CLOSING] <= 0:
        return False
    if prm[PRM_CLOSE_ALL] <= 0:
        for j in range(rel.shape[0]):
            if olow[j]:
                return False
    return _ring_closed(in_form, prx, pry, rel, oinf, bear)


@njit(cache=True, inline="always")
def _member_gaps(prx, pry, rel, oinf, reach):
    """(g⁺, g⁻) rad: the angular gaps around the prey from this robot to the nearest ring
    members counter-clockwise and clockwise (2π where none), as ``ring._gap_pair``. The
    members are the other robots in formation mode and those within ``reach`` m of the prey
    (joining: ``join_reach``), so the ring makes room for a robot on its way in rather than
    spreading over the slots as if it were all there is. ``prx, pry``: the prey relative to
    this robot; ``rel`` (J, 2) the others; ``oinf`` (J,) their formation flags."""
    own = math.atan2(-pry, -prx)
    gp, gm = TWO_PI, TWO_PI
    for j in range(rel.shape[0]):
        x, y = rel[j, 0] - prx, rel[j, 1] - pry  # robot j relative to the prey
        if not (oinf[j] or _norm(x, y) <= reach):
            continue
        diff = _mod_two_pi(math.atan2(y, x) - own)
        if diff > 0.0:
            gp = min(gp, diff)
            gm = min(gm, TWO_PI - diff)
    return gp, gm


@njit(cache=True, inline="always")
def _prey_to_wall(wx, wy, prx, pry):
    """(n̂x, n̂y, h): a sensed wall's outward unit normal and the prey's distance to it along
    that normal (m), from the robot's vector to the wall's nearest point (``wx``, ``wy``) and
    the prey relative to the robot (egocentric); h = −1 for a zero vector (no wall: the
    arena's free space excludes a robot centre on a wall)."""
    dist = _norm(wx, wy)
    if dist <= 0.0:
        return 0.0, 0.0, -1.0
    nx, ny = wx / dist, wy / dist
    return nx, ny, dist - (prx * nx + pry * ny)


@njit(cache=True, inline="always")
def _wall_gaps(g_plus, g_minus, prx, pry, walls, ring, prm):
    """(g⁺, g⁻) rad of ``_member_gaps`` with the arena's walls as closed arcs of the ring.

    ``walls`` (W, 2) m: this robot's vector to the nearest point of each wall (egocentric;
    W = 0: none, the gaps come back as given). A robot on the ring of radius ``ring`` m about
    the prey at bearing θ keeps d + δ off wall w (outward normal n̂ at angle φ, the prey h m
    from the wall) iff h − ring·cos(θ − φ) ≥ d + δ: the arc |θ − φ| < acos((h − d − δ)/ring)
    is cut off (none if that ratio is ≥ 1). Each arc's edge counts as a mirror — the gap from
    a robot to the edge counts twice — so the robots spread evenly over the free arc with half
    a gap at each end (a robot at the edge stands where a mirrored neighbour would put it: the
    ring closes on the wall). A robot inside a cut-off arc is sent out by its nearer edge (the
    gap on the other side set to 0). Without walls the paper's law is unchanged."""
    nw = walls.shape[0]
    if nw == 0 or ring <= 0.0:
        return g_plus, g_minus
    clear = prm[PRM_D] + prm[PRM_MARGIN]
    own = math.atan2(-pry, -prx)  # this robot's bearing from the prey
    for w in range(nw):
        nx, ny, h = _prey_to_wall(walls[w, 0], walls[w, 1], prx, pry)
        if h < 0.0:
            continue
        ratio = (h - clear) / ring
        if ratio >= 1.0:
            continue
        half = math.acos(max(ratio, -1.0))
        phi = math.atan2(ny, nx)
        off = _wrap(own - phi)
        if abs(off) < half:  # inside the cut-off arc: out by the nearer edge
            if off >= 0.0:
                g_minus = 0.0
            else:
                g_plus = 0.0
            continue
        to_lo = _mod_two_pi((phi - half) - own)  # ccw to the arc's near edge
        to_hi = _mod_two_pi(own - (phi + half))  # cw to its far edge
        g_plus = min(g_plus, 2.0 * to_lo)
        g_minus = min(g_minus, 2.0 * to_hi)
    return g_plus, g_minus


@njit(cache=True, inline="always")
def _obstacle_gaps(g_plus, g_minus, prx, pry, pvx, pvy, orel, orad, ring, prm):
    """(g⁺, g⁻) rad with the arcs of the ring that the sensed obstacles cut off kept empty
    (``PRM_OBSTACLE_ARCS``: ``controller.obstacle_arcs``; off: returned as given).

    ``pvx, pvy`` m/s: the prey's velocity as fed forward (``_wall_stopped_velocity``);
    ``orel``/``orad`` (K, 2)/(K,) m: the obstacles' centres relative to this robot and their
    radii (0: no obstacle). The ring of radius ρ = ``ring`` m about the prey passes within
    R_k + d + δ of obstacle k (centre at D m from the prey, bearing φ) on the arc
    |θ − φ| < acos((ρ² + D² − (R_k + d + δ)²) / (2ρD)): no robot can hold a slot there (one
    that tries is pushed around the obstacle, out of the capture band). The arc is a
    constraint on the paper's gap law, not a wall: a robot inside it leaves by its nearer edge
    (the gap on the other side set to 0); one outside, at angle a to an edge, turns toward
    that edge no faster than (k_φ/2)·a plus the edge's own turn about the prey (φ̇ = (c − p) ×
    (−v_p) / D²: the obstacle stands, the prey moves — a prey circling an obstacle turns its
    arc at v_p/D), so the angle to the edge shrinks at most at rate k_φ/2 and the robot never
    enters: g⁺ ≤ g⁻ + a_ccw + (2/k_φ) φ̇, g⁻ ≤ g⁺ + a_cw − (2/k_φ) φ̇. Where the arc fits
    inside a gap of the uniform ring (width ≤ 2π/N) and stands, the law is the paper's (the
    ring turns until the arc lies in a gap); a wider arc holds the robots beside it at its
    edges and the others spread evenly between: gaps of (2π − arc)/(N − 1), the least widest
    gap a ring with the arc empty can have. (A wall's arc is mirrored instead,
    ``_wall_gaps``: half a gap at each edge, the wall bounding the gap beside it; around a
    disc the prey can run, that would leave the arc plus a whole gap open — 195° for N = 3
    beside a 110° arc.) An obstacle clear of the ring circle (ratio ≥ 1: the ring passes
    outside or inside it) changes nothing, nor one that covers the whole ring
    (ratio ≤ −1)."""
    if prm[PRM_OBSTACLE_ARCS] <= 0 or ring <= 0.0:
        return g_plus, g_minus
    clear = prm[PRM_D] + prm[PRM_MARGIN]
    own = math.atan2(-pry, -prx)  # this robot's bearing from the prey
    lead = 2.0 / prm[PRM_KPHI]  # s: the gap law turns at (k_φ/2)·(g⁺ − g⁻)
    lo, hi = INF, INF  # the caps on g⁺ − g⁻ and g⁻ − g⁺ (rad)
    inside, out_ccw = False, False
    for k in range(orel.shape[0]):
        if orad[k] <= 0.0:
            continue
        cx, cy = orel[k, 0] - prx, orel[k, 1] - pry  # the obstacle relative to the prey
        dist = _norm(cx, cy)
        if dist <= 0.0:
            continue
        reach = orad[k] + clear
        ratio = (ring * ring + dist * dist - reach * reach) / (2.0 * ring * dist)
        if ratio >= 1.0 or ratio <= -1.0:
            continue
        half = math.acos(ratio)
        phi = math.atan2(cy, cx)
        off = _wrap(own - phi)
        if abs(off) < half:  # inside the arc: out by its nearer edge
            if not inside:
                inside, out_ccw = True, off >= 0.0
            continue
        # the arc's turn about the prey (rad/s): the obstacle stands, the prey moves
        turn = (cy * pvx - cx * pvy) / (dist * dist)
        lo = min(lo, _mod_two_pi((phi - half) - own) + lead * turn)  # ccw edge ahead
        hi = min(hi, _mod_two_pi(own - (phi + half)) - lead * turn)  # cw edge behind
    if inside:
        return (g_plus, 0.0) if out_ccw else (0.0, g_minus)
    return min(g_plus, g_minus + lo), min(g_minus, g_plus + hi)


@njit(cache=True, inline="always")
def _ring_radius(pvx, pvy, prm):
    """The radius (m) of the ring the formation law aims at: l0, or — with ``PRM_TRAP_RING``
    (``controller.trap_ring``) where N evenly spaced robots at l0 cannot trap a prey this fast
    — TRAP_FACTOR × the largest radius that does, r_c / (sin θ − λ cos θ) (θ = π/N, λ = vi /
    |v_p|, r_c = d + r_p: the capture rule's *guarded* for an escape through a gap's
    bisector, which crosses the fence at ρ cos θ, ρ sin θ from both robots)."""
    l0 = prm[PRM_L0]
    vp = _norm(pvx, pvy)
    if prm[PRM_TRAP_RING] <= 0 or vp <= MOVING_SPEED:
        return l0
    theta = prm[PRM_RING_HALF]
    slack = math.sin(theta) - (prm[PRM_VI] / vp) * math.cos(theta)
    if slack <= 0:
        return l0
    return min(l0, TRAP_FACTOR * (prm[PRM_D] + prm[PRM_PREY_R]) / slack)


@njit(cache=True, inline="always")
def _wall_stopped_velocity(pvx, pvy, prx, pry, walls, prm):
    """The prey's velocity (m/s) as the walls let it move over the next step: for each sensed
    wall (``walls`` (W, 2) m, egocentric), its component toward the wall cut so that the
    prey's disc reaches the wall at most (the world stops a body at a wall and slides it
    along: ``kernels.sweep``). The observation gives the prey's drive — heading × speed —
    which a prey pressed into a wall keeps while it does not move; fed forward as it is, the
    ring would drive into the wall beside it. Unchanged without walls or away from them."""
    dt, rp = prm[PRM_DT], prm[PRM_PREY_R]
    for w in range(walls.shape[0]):
        nx, ny, h = _prey_to_wall(walls[w, 0], walls[w, 1], prx, pry)
        if h < 0.0:
            continue
        room = max(h - rp, 0.0) / dt  # m/s toward the wall left
        toward = pvx * nx + pvy * ny
        if toward > room:
            pvx, pvy = pvx - (toward - room) * nx, pvy - (toward - room) * ny
    return pvx, pvy


@njit(cache=True, inline="always")
def _formation_velocity(prx, pry, pvx, pvy, g_plus, g_minus, rate, target, prm):
    """u = v̂p + s·c, c = k_r(l*−ρ)ê_r + ρ ω ê_φ, ω = (k_φ/2)(g⁺ − g⁻) (m/s): v̂p the prey's
    mean velocity over the next step at turn ``rate`` rad/s (its chord / dt,
    guidance.predicted_prey_velocity), l* = ``target`` m, and s ∈ [0, 1] the largest factor
    with |v̂p + s·c| ≤ vi: the correction keeps its direction and gets all the authority the
    robot has left in that direction, from vi − |v̂p| (along the prey's velocity) to vi + |v̂p|
    (against it). (The v1 law capped |c| at vi − |v̂p| in every direction: at vp/vi = 0.9 that
    left 0.3 m/s to a robot beside the prey, which can correct at √(vi² − vp²) = 1.3 m/s.) A
    prey as fast as the robots leaves nothing: s = 0."""
    half = 0.5 * rate * prm[PRM_DT]
    c, s = math.cos(half), math.sin(half)
    sc = _sinc(half / PI)
    fx, fy = (c * pvx - s * pvy) * sc, (s * pvx + c * pvy) * sc
    ox, oy = -prx, -pry  # robot relative to prey
    rho = _norm(ox, oy)
    inv = max(rho, 1e-9)
    erx, ery = ox / inv, oy / inv
    epx, epy = -ery, erx
    omega = 0.5 * prm[PRM_KPHI] * (g_plus - g_minus)
    radial = prm[PRM_KR] * (target - rho)
    cx = radial * erx + (rho * omega) * epx
    cy = radial * ery + (rho * omega) * epy
    vi = prm[PRM_VI]
    c2 = cx * cx + cy * cy
    free = vi * vi - (fx * fx + fy * fy)
    scale = 0.0
    if free > 0 and c2 > 0:
        # The positive root of |f + s c|² = vi², capped at 1.
        fc = fx * cx + fy * cy
        scale = min(1.0, (math.sqrt(fc * fc + c2 * free) - fc) / c2)
    return fx + cx * scale, fy + cy * scale


# -- one robot's step -----------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _paper_row(speed, in_form, prx, pry, pvx, pvy, orel, orad, rel, vel, oinf, olow, alpha,
               m_oside, m_aside, m_partner, m_aspect, m_rate, m_seen, prm, tracking, avoidance,
               offsets, s, walls):
    """One control step of the paper's controller for one robot's view (SI units, egocentric;
    ``orel``/``orad`` (K, 2)/(K,) obstacles, ``rel``/``vel``/``oinf``/``olow`` (J, ...) the other
    robots), *before* the last safety layer (``_separation_filter``). ``m_*``: the robot's
    memory; ``s``: the ``Scratch`` arrays; ``walls`` (W, 2) m the sensed arena walls
    (``controller.sense_walls``; W = 0: none), read by the formation law (``_wall_gaps``) —
    the caller also lists them among ``orel``/``orad`` as discs, for every avoidance law; the
    formation law keeps the obstacles' arcs of the ring empty too (``_obstacle_gaps``).
    Returns (cmd_x, cmd_y m/s egocentric, mode,
    obstacle_side, avoid_side, partner, prey_aspect rad, prey_turn_rate rad/s, prey_seen)."""
    vi, d, margin = prm[PRM_VI], prm[PRM_D], prm[PRM_MARGIN]
    nj, nk = rel.shape[0], orel.shape[0]
    beta = math.atan2(pry, prx)  # the line of sight
    rate, aspect, seen = _estimate_turn_rate(speed, prx, pry, pvx, pvy, m_aspect, m_rate,
                                             m_seen, prm, beta)
    reach = prm[PRM_JOIN_REACH]
    if in_form or _norm(prx, pry) <= reach:
        # A ring member: in formation mode, or joining (within R_join of the prey, on its way
        # in). Members run the formation law and never yield; the gaps are to the nearest
        # members, joiners included, so the ring opens a slot for each robot coming in.
        # The final phase of contact capture closes onto the prey's centre (the radial term
        # then runs at its saturation); the gap term keeps the robots spread. All robots close
        # if they fit around the prey at contact range, else the lowest index.
        # A joining robot aims at JOIN_TARGET·l0: aiming at l0 it would approach it only
        # asymptotically and never enter formation mode (latched at r ≤ l0).
        closing = _closing(in_form, prx, pry, rel, oinf, olow, prm, s.bear)
        ring = _ring_radius(pvx, pvy, prm)
        target = 0.0 if closing else (ring if in_form else JOIN_TARGET * ring)
        g_plus, g_minus = _member_gaps(prx, pry, rel, oinf, reach)
        g_plus, g_minus = _wall_gaps(g_plus, g_minus, prx, pry, walls, target, prm)
        fvx, fvy = _wall_stopped_velocity(pvx, pvy, prx, pry, walls, prm)
        g_plus, g_minus = _obstacle_gaps(g_plus, g_minus, prx, pry, fvx, fvy, orel, orad,
                                         target, prm)
        fx, fy = _formation_velocity(prx, pry, fvx, fvy, g_plus, g_minus, rate, target, prm)
        # Formation robots keep off obstacles too, under every rule (their side is remembered
        # in obstacle_side, as a tracking robot's is). Their tracking laws would be discarded:
        # they are not evaluated (a ring member never yields, so no avoidance either).
        cx, cy, obs_side = _formation_obstacle_safety(fx, fy, m_oside, rel, vel, orel, orad, prm,
                                                      offsets, s.relevant, s.rad, s.infl,
                                                      s.near)
        mode = MODE_FORMATION if in_form else MODE_JOINING
        return cx, cy, mode, obs_side, 0, -1, aspect, rate, seen
    # -- tracking law (spec §2)
    if tracking == TRACK_PURE:
        h = beta
    elif tracking == TRACK_COLLISION_COURSE:
        vp = _norm(pvx, pvy)
        psi = math.atan2(pvy, pvx) - beta
        a = math.asin(_clip(vp * math.sin(psi) / vi, -1.0, 1.0))
        h = beta + (a if vp > 1e-9 else 0.0)
    else:
        h = beta + alpha
    # -- obstacles nearer than the prey, inflated by d + δ; |α| kept below π/2 about the LOS
    r_prey = _norm(prx, pry)
    for k in range(nk):
        s.infl[k] = orad[k] + d + margin if orad[k] > 0 else 0.0
        s.considered[k] = _norm(orel[k, 0], orel[k, 1]) - orad[k] < r_prey
    h, obs_active, obs_side, _ = obstacle_deflection_row(
        h, orel, s.infl, s.considered, prm[PRM_OBSTACLE_RANGE], m_oside, True, beta, PI / 2)
    # -- priority rule (spec §4): this robot acts for a pair if the other is in formation, or
    # it is farther from the prey (ties: the lower index acts).
    for j in range(nj):
        r_other = _norm(prx - rel[j, 0], pry - rel[j, 1])
        tie = abs(r_prey - r_other) <= TIE_TOL * max(r_prey, 1.0)
        farther = r_prey > r_other and not tie
        acts = oinf[j] or farther or (tie and not olow[j])
        s.relevant[j] = acts and _norm(rel[j, 0], rel[j, 1]) < prm[PRM_AVOID_RANGE]
    sp = vi
    avoid_active, avoid_side, partner = False, 0, -1
    if avoidance == AVOID_ROBUST:
        h, avoid_active, avoid_side = _robust_avoidance(
            h, rel, vel, oinf, s.relevant, m_aside, orel, orad, prm, offsets, s.rad, s.infl,
            s.near)
    elif avoidance == AVOID_PAPER:
        h, avoid_active, avoid_side, partner, sp = _paper_avoidance(
            h, speed, pvx, pvy, rel, vel, oinf, s.relevant, m_aside, m_partner, prm, s.tcpa,
            s.dist, s.threat, s.hold)
    cx, cy = sp * math.cos(h), sp * math.sin(h)
    mode = MODE_AVOIDANCE if avoid_active else (MODE_OBSTACLE if obs_active else MODE_TRACKING)
    return (cx, cy, mode, obs_side, avoid_side if avoid_active else 0, partner, aspect, rate,
            seen)
