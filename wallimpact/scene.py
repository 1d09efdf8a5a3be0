"""The scene geometry shared by both solvers: fluid boxes, rigid walls, probe segments.

``scene.kind: wall_impact`` (the paper's set-up, section 4) is expanded here into the
same primitives as ``scene.kind: custom``, so the solvers only ever see one geometry
model:

* fluid rectangles with an initial velocity and a hydrostatic initial pressure below
  each box's top;
* rigid walls as polylines; the solid is the band of thickness ``wall_thickness`` on the
  right of the polyline's direction (so walking along a wall, the liquid is on the left);
* probe segments on wall surfaces, where wall pressure is sampled (liquid on the left).

Coordinates: x horizontal toward the wall, y up, gravity along -y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from matplotlib.path import Path as _MplPath

from .config import Config, ConfigError


@dataclass(frozen=True)
class FluidBox:
    """A rectangle of liquid [x0, x1] x [y0, y1] moving at (u, v); hydrostatic below y1."""

    x0: float
    y0: float
    x1: float
    y1: float
    u: float = 0.0
    v: float = 0.0

    @property
    def area(self) -> float:
        return (self.x1 - self.x0) * (self.y1 - self.y0)


@dataclass(frozen=True)
class Wall:
    """A rigid wall: a polyline with the solid band of ``thickness`` on its right."""

    points: tuple[tuple[float, float], ...]
    thickness: float

    def solid_polygon(self) -> np.ndarray:
        """The solid band as a closed polygon [n, 2] (mitred offset of the polyline to its right)."""
        p = np.asarray(self.points, dtype=float)
        d = np.diff(p, axis=0)
        d /= np.linalg.norm(d, axis=1)[:, None]
        right = np.column_stack([d[:, 1], -d[:, 0]])
        offset = np.empty_like(p)
        offset[0] = p[0] + self.thickness * right[0]
        offset[-1] = p[-1] + self.thickness * right[-1]
        for k in range(1, len(p) - 1):
            n1, n2 = right[k - 1], right[k]
            denom = 1.0 + float(n1 @ n2)
            if denom < 1e-6:  # a 180-degree turn: no sensible miter
                raise ValueError(f"wall turns back on itself at {tuple(p[k])}")
            offset[k] = p[k] + self.thickness * (n1 + n2) / denom
        return np.vstack([p, offset[::-1]])


@dataclass(frozen=True)
class ProbeSegment:
    """A straight piece of wall surface from a to b; the liquid is on its left."""

    a: tuple[float, float]
    b: tuple[float, float]

    @property
    def length(self) -> float:
        return math.dist(self.a, self.b)


@dataclass(frozen=True)
class Scene:
    """Everything a solver needs to know about the geometry and the initial state."""

    kind: str
    fluids: tuple[FluidBox, ...]
    walls: tuple[Wall, ...]
    probe_segments: tuple[ProbeSegment, ...]
    gravity: float
    bounds: tuple[float, float, float, float]  # (xmin, ymin, xmax, ymax): where anything may go
    decisions: tuple[tuple[str, float, str], ...] = field(default=())  # (what, value, why)
    angle_deg: float | None = None
    v0: float | None = None

    @property
    def liquid_area(self) -> float:
        return sum(b.area for b in self.fluids)

    def solid_polygons(self) -> list[np.ndarray]:
        return [w.solid_polygon() for w in self.walls]

    def in_solid(self, xy: np.ndarray, radius: float = 0.0) -> np.ndarray:
        """Boolean mask: which points [n, 2] lie inside a wall's solid band.

        ``radius`` > 0 shrinks the test polygons' tolerance (points within ``radius`` of the
        surface count as outside), < 0 grows it.
        """
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        mask = np.zeros(len(xy), dtype=bool)
        for poly in self.solid_polygons():
            mask |= points_in_polygon(poly, xy, radius)
        return mask

    def describe(self) -> list[str]:
        """One line per extent the scene builder decided, with its reason."""
        return [f"{what} = {value:.4g}: {why}" for what, value, why in self.decisions]


def points_in_polygon(poly: np.ndarray, xy: np.ndarray, radius: float = 0.0) -> np.ndarray:
    """Boolean mask of the points [n, 2] inside the polygon [m, 2] (not closed: the last
    vertex connects to the first).  radius > 0 shrinks the polygon by about that distance."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    closed = np.vstack([poly, poly[:1]])  # matplotlib ignores the last vertex of a closed path
    inside = _MplPath(closed, closed=True).contains_points(xy)
    if radius == 0.0:
        return inside
    if radius > 0:  # shrink: only points already inside need a distance
        idx = np.nonzero(inside)[0]
        inside[idx] = distance_to_polyline(closed, xy[idx]) > radius
        return inside
    return inside | (distance_to_polyline(closed, xy) <= -radius)


def distance_to_polyline(points: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point [n, 2] to the polyline [m, 2]."""
    best = np.full(len(xy), np.inf)
    for a, b in zip(points[:-1], points[1:]):
        d = b - a
        t = np.clip(((xy - a) @ d) / max(float(d @ d), 1e-300), 0.0, 1.0)
        best = np.minimum(best, np.hypot(*(xy - (a + t[:, None] * d)).T))
    return best


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def wall_impact_geometry(angle_deg: float, length: float, h0: float, gap: float) -> dict:
    """Where the paper's block and wall stand (wall foot at the origin).

    The wall's upward direction is (-sin a, cos a).  The block's front face is placed
    ``gap`` (horizontally) from the wall at the height where the two are closest: the
    block's top front corner when a > 0 (the wall leans over the water), its bottom front
    corner when a <= 0.
    """
    a = math.radians(angle_deg)
    x_front = -gap - max(0.0, h0 * math.tan(a))
    return {"x_front": x_front, "x_rear": x_front - length, "up": (-math.sin(a), math.cos(a))}


def build(config: Config) -> Scene:
    """Expand the config's scene section into fluid boxes, walls and probe segments."""
    sc = config.scene
    if sc.kind == "custom":
        return _build_custom(config)
    return _build_wall_impact(config)


def _build_wall_impact(config: Config) -> Scene:
    sc = config.scene
    g, v0, h0 = sc.gravity, sc.v0, sc.h0
    geo = wall_impact_geometry(sc.angle_deg, sc.length, h0, sc.gap)
    decisions = []

    lowest = h0 + 2 * sc.wall_thickness  # the wall stands above the block, by two wall thicknesses
    if sc.wall_height is not None:
        wall_height = max(sc.wall_height, lowest)
        why = "set in the config" if wall_height == sc.wall_height else (
            f"scene.wall_height = {sc.wall_height:g} m raised to h0 + 2 scene.wall_thickness = {lowest:g} m: "
            "a wall lower than the block would let the block pass over it")
        decisions.append(("wall height [m]", wall_height, why))
    else:
        head = v0 * v0 / (2 * g) if g > 0 else 2.0 * h0
        wall_height = max(h0 + sc.runup_factor * head, lowest)
        decisions.append(("wall height [m]", wall_height,
                          f"h0 + {sc.runup_factor:g} * v0^2/(2g) (at least h0 + 2 scene.wall_thickness): the "
                          "stagnation head of the block with a margin for the run-up jet; water above it overtops "
                          "and leaves the domain"))

    if sc.floor_behind is not None:
        floor_behind = sc.floor_behind
        decisions.append(("floor behind the block [m]", floor_behind, "set in the config"))
    else:
        # The rear face collapses backwards like a dam break: its tip moves at most 2 sqrt(g h0)
        # relative to the water (Ritter), i.e. 2 sqrt(g h0) - v0 backwards in the wall's frame.
        retreat = max(0.0, 2.0 * math.sqrt(g * h0) - v0) * config.run.t_end
        floor_behind = max(0.1, retreat + 0.05)
        decisions.append(("floor behind the block [m]", floor_behind,
                          "how far the rear collapse front (Ritter speed 2 sqrt(g h0) - v0) travels back "
                          "in run.t_end; water past it falls off the floor and leaves the domain"))

    # The block is simulated whole: the study (results/tradeoff, docs/study.md "Model only what a scene
    # requires") found that a 2 m block changes the impulse over 0.3 s by a median 7-9% and
    # the quasi-static peak by 3-4%, above the 1% a truncation may cost.
    decisions.append(("block length simulated [m]", sc.length,
                      "the whole block (scene.length): a 2 m block changed the 0.3 s impulse by a median 7-9% "
                      "in the study (results/tradeoff), more than the 1% a truncation may cost"))
    run = config.run
    if run.stop_fraction > 0:
        why = (f"run.t_end is the hard cap; the end-time rule stops earlier once the quasi-static force has "
               f"stayed below {run.stop_fraction:g} of its maximum for {run.stop_hold:g} s")
    else:
        why = ("run.t_end; the end-time rule is off (run.stop_fraction = 0): replayed on the 114-case sweep "
               "it saved 4-18% of the simulated time but cut late peaks by up to 29% in 2-5 cases")
    decisions.append(("end time [s]", run.t_end, why))

    up = geo["up"]
    top = (up[0] * wall_height / up[1], wall_height)
    x_start = geo["x_rear"] - floor_behind
    wall = Wall(points=((x_start, 0.0), (0.0, 0.0), top), thickness=sc.wall_thickness)
    block = FluidBox(geo["x_rear"], 0.0, geo["x_front"], h0, v0, 0.0)
    probes = (ProbeSegment((0.0, 0.0), top),)

    # Water that falls off the floor's rear end or rises above the wall's top leaves the
    # domain: the bounds are exactly the floor's start and the wall's top.
    poly = wall.solid_polygon()
    bounds = (float(x_start), float(-sc.wall_thickness), float(max(poly[:, 0].max(), 0.0) + 0.1 * h0),
              float(wall_height))
    decisions.append(("domain [m]", bounds[2] - bounds[0],
                      f"x from {bounds[0]:.3f} to {bounds[2]:.3f}, y from {bounds[1]:.3f} to {bounds[3]:.3f}: "
                      "the floor, the block and the wall with its run-up"))
    return Scene(kind="wall_impact", fluids=(block,), walls=(wall,), probe_segments=probes, gravity=g,
                 bounds=bounds, decisions=tuple(decisions), angle_deg=sc.angle_deg, v0=v0)


# A custom fluid box may overlap a wall's solid band by up to this fraction of its area: that part
# is not liquid (the scene's decisions say how much), which is a legitimate way to fill the open
# region beside a sloping wall with one box.  More than half of a box inside a solid is a mistake
# (most often a wall drawn with its solid on the liquid's side).
MAX_BOX_IN_WALL = 0.5


def _segments_cross(a, b, c, d) -> bool:
    """Whether the segments ab and cd intersect (touching included)."""
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    def on(p, q, r):
        return min(p[0], q[0]) - 1e-12 <= r[0] <= max(p[0], q[0]) + 1e-12 and \
            min(p[1], q[1]) - 1e-12 <= r[1] <= max(p[1], q[1]) + 1e-12
    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    if (o1 > 0) != (o2 > 0) and (o3 > 0) != (o4 > 0) and o1 != 0 and o2 != 0 and o3 != 0 and o4 != 0:
        return True
    return any(o == 0 and on(p, q, r) for o, p, q, r in ((o1, a, b, c), (o2, a, b, d), (o3, c, d, a), (o4, c, d, b)))


def check_custom_geometry(fluids, walls, probes, depth: float) -> list[str]:
    """Refuse (ConfigError naming the item) a wall that crosses or turns back on itself, a fluid
    box mostly inside a wall's solid (above MAX_BOX_IN_WALL of its area; the message says which
    side is solid), a probe segment that does not lie on a wall's surface with the liquid on its
    left; return the scene decisions for a box that overlaps a wall a little."""
    notes = []
    for i, w in enumerate(walls):
        p = w.points
        closed = len(p) > 3 and math.dist(p[0], p[-1]) < 1e-12  # a loop: its last segment meets its first
        for a in range(len(p) - 1):
            for b in range(a + 2, len(p) - 1):
                if closed and a == 0 and b == len(p) - 2:
                    continue
                if _segments_cross(p[a], p[a + 1], p[b], p[b + 1]):
                    raise ConfigError(f"scene.walls[{i}]: its segments {a} and {b} cross; expected a polyline that "
                                      "does not intersect itself (draw crossing walls as separate polylines)")
        try:
            w.solid_polygon()
        except ValueError as exc:
            raise ConfigError(f"scene.walls[{i}]: it {exc}; expected a polyline that does not double back") from None
    polys = [w.solid_polygon() for w in walls]
    for i, b in enumerate(fluids):
        n = 60
        xs = b.x0 + (np.arange(n) + 0.5) * (b.x1 - b.x0) / n
        ys = b.y0 + (np.arange(n) + 0.5) * (b.y1 - b.y0) / n
        xy = np.column_stack([np.repeat(xs, n), np.tile(ys, n)])
        for k, poly in enumerate(polys):
            frac = float(points_in_polygon(poly, xy).mean())
            if frac > MAX_BOX_IN_WALL:
                raise ConfigError(
                    f"scene.fluid[{i}]: {frac:.0%} of the box lies inside the solid of scene.walls[{k}]; expected at "
                    f"most {MAX_BOX_IN_WALL:.0%}. A wall's solid is the band on the right of its direction (walking "
                    "from its first point to its last); reversing the wall's points puts the solid on the other side")
            if frac > 0:
                notes.append((f"fluid box {i} inside wall {k} [fraction]", frac,
                              f"{frac:.0%} of scene.fluid[{i}] lies inside the solid of scene.walls[{k}]: that part "
                              "is not liquid; the liquid fills the open part of the box"))
    tol = max(1e-6, 0.01 * depth)
    for i, seg in enumerate(probes):
        pts = np.array([seg.a, seg.b, (0.5 * (seg.a[0] + seg.b[0]), 0.5 * (seg.a[1] + seg.b[1]))])
        dist = np.min([distance_to_polyline(np.asarray(w.points, float), pts) for w in walls], axis=0) \
            if walls else np.full(3, np.inf)
        if dist.max() > tol:
            j = int(np.argmax(dist))
            raise ConfigError(f"scene.probes[{i}]: its point {tuple(round(float(c), 6) for c in pts[j])} is "
                              f"{dist[j]:.3g} m from the nearest wall; expected a segment on a wall's surface (within "
                              f"{tol:.3g} m, 1% of the liquid depth)")
        d = np.subtract(seg.b, seg.a) / seg.length
        left = pts[2] + 2 * tol * np.array([-d[1], d[0]])
        if polys and any(points_in_polygon(poly, left[None, :])[0] for poly in polys):
            raise ConfigError(f"scene.probes[{i}]: the solid lies on the left of the segment's direction; expected "
                              "the liquid on its left (reverse its two points)")
    return notes


def _build_custom(config: Config) -> Scene:
    sc = config.scene
    fluids = tuple(FluidBox(*b["box"], *b["velocity"]) for b in sc.fluid)
    walls = tuple(Wall(points=tuple(tuple(p) for p in line), thickness=sc.wall_thickness) for line in sc.walls)
    probes = tuple(ProbeSegment(tuple(s[0]), tuple(s[1])) for s in sc.probes)
    depth = min(min(b.x1 - b.x0, b.y1 - b.y0) for b in fluids)
    notes = check_custom_geometry(fluids, walls, probes, depth)
    pts = [np.array([[b.x0, b.y0], [b.x1, b.y1]]) for b in fluids]
    pts += [w.solid_polygon() for w in walls]
    pts += [np.array([p.a, p.b]) for p in probes]
    allpts = np.vstack(pts)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    height = max(b.y1 for b in fluids) - min(b.y0 for b in fluids)
    margin = max(0.1 * height, 1e-3)
    bounds = (float(lo[0] - margin), float(lo[1] - margin), float(hi[0] + margin), float(hi[1] + margin))
    decisions = (("domain [m]", bounds[2] - bounds[0],
                  f"x from {bounds[0]:.3f} to {bounds[2]:.3f}, y from {bounds[1]:.3f} to {bounds[3]:.3f}: "
                  "the bounding box of the boxes, walls and probes with a margin of 10% of the liquid depth"),
                 *notes)
    return Scene(kind="custom", fluids=fluids, walls=walls, probe_segments=probes, gravity=sc.gravity,
                 bounds=bounds, decisions=decisions)
