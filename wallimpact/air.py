"""Trapped air: adiabatic pockets, the bookkeeping both solvers share.

A single-phase solver's void is at p = 0. Where the liquid seals a region of void off from the
open atmosphere — at alpha > 0 the block's top corner meets the overhanging wall and closes a
pocket between its face, the wall and the floor — that void is air, and it pushes back: each
pocket carries a uniform gauge pressure

    p = p_atm ((V_atm / V)^gamma - 1)

from its volume V and the volume V_atm its air would take at the atmospheric pressure p_atm
(Bagnold 1939's adiabatic piston; Flow-3D's "adiabatic bubble" model for a code with no air
phase). At sealing V_atm = V (the air was at p_atm); the solver then applies p as the free-surface
pressure of the liquid around the pocket and as the pressure the wall feels inside it.

Each solver labels its void into connected regions every step and reports, for every region, its
volume, whether it reaches the open atmosphere, and how much of it was atmosphere or which pocket
at the previous labelling (the overlap, as void volume). From that the :class:`PocketTracker`

* seals a region that was atmosphere and is not any more (V_atm = its volume);
* carries a pocket on (its V_atm), splits it in proportion to the volume each part takes of it,
  merges pockets by adding their V_atm (the air of one adiabat: the same p_atm and gamma);
* vents a pocket that reaches the atmosphere again (back to 0 gauge, its air lost to the open);
* drops a pocket whose volume falls below ``min_volume`` (the grid cannot hold it any more: it is
  gone, dissolved into the numerical mixture); a small region splitting off a pocket takes no air
  with it (the rest of the pocket keeps it);
* leaves a region born inside the liquid (cavitation: vapour, no air) at p = 0, the single-phase
  void's pressure, as without the air model; and so a region of which less than half
  (``VAPOUR_SHARE``) was air at the previous labelling (atmosphere or pocket) is a cavitation void
  too, at p = 0, whatever pocket it touched: a pocket's own volume changes by well under 1% between
  two labellings, so only a void grown in the liquid makes up most of a region.  Without this a
  sliver of a pocket's air spread over a large cavitation void would hold it near absolute zero
  (-p_atm gauge) while the same void without the sliver sits at 0.  A sliver's air stays with
  the rest of its pocket; where most of a pocket went into such voids, the air of that part goes
  with it (the rest keeps its own share); a pocket with no other part ends ``vapour``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

VAPOUR_SHARE = 0.5  # a region less than this share of which was air at the last labelling is vapour


def first_sealed(pocket_id, t_sealed) -> int:
    """The index of the first pocket sealed in the columns of :meth:`PocketTracker.table` (the
    lowest id on a tie): the one the first contact traps, which the summary and air_pockets.csv
    report; -1 without pockets."""
    if len(pocket_id) == 0:
        return -1
    return int(np.lexsort((pocket_id, t_sealed))[0])


@dataclass
class Pocket:
    id: int
    v_atm: float  # m^2 (per metre of width): the air's volume at p_atm
    t_sealed: float
    volume: float = 0.0
    pressure: float = 0.0  # gauge [Pa]
    max_pressure: float = 0.0
    min_volume_seen: float = float("inf")
    v_sealed: float = 0.0
    t_ended: float = float("nan")
    how_ended: str = ""  # "" (live), "vented", "merged", "vapour", "gone"
    parents: tuple = field(default_factory=tuple)


class PocketTracker:
    """The pockets of one run: their ids, air, pressure and history (see the module docstring)."""

    def __init__(self, p_atm: float, gamma: float, min_volume: float):
        self.p_atm, self.gamma, self.min_volume = p_atm, gamma, min_volume
        self.live: dict[int, Pocket] = {}
        self.ended: list[Pocket] = []
        self.next_id = 1
        self.n_sealed = 0

    def gauge(self, v_atm: float, volume: float) -> float:
        return self.p_atm * ((v_atm / volume) ** self.gamma - 1.0)

    def update(self, t: float, volume: np.ndarray, atmosphere: np.ndarray, from_atm: np.ndarray,
               overlap: np.ndarray, slots: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """One labelling's regions -> (pocket id of each region: >0 a pocket, 0 the atmosphere,
        -1 none; gauge pressure of each region [Pa]).

        ``volume[c]`` the void volume of region c, ``atmosphere[c]`` whether it reaches the open
        atmosphere now, ``from_atm[c]`` the part of its volume that was atmosphere at the last
        labelling, ``overlap[c, s]`` the part that was the live pocket ``slots[s]``."""
        n, m = len(volume), len(slots)
        # Python lists: a labelling has a few regions and pockets, fewer than a numpy call's own
        # cost pays for (the sums stay numpy's: over many regions it adds pairwise, not left to right).
        overlap = np.asarray(overlap, dtype=float).reshape(n, m)
        vols = np.asarray(volume, dtype=float).tolist()
        atm = np.asarray(atmosphere, dtype=bool).tolist()
        from_atm = np.asarray(from_atm, dtype=float)
        from_atms = from_atm.tolist()
        ov = overlap.tolist()
        ids = [0 if a else -1 for a in atm]
        pressure = [0.0] * n
        was_air = (from_atm + overlap.sum(axis=1)).tolist()
        vapour = [not a and w < VAPOUR_SHARE * v for a, w, v in zip(atm, was_air, vols)]
        # A region too small to hold air keeps none: its part of a pocket's air stays with the rest of the
        # pocket (the regions that can hold it, and the atmosphere's part, which is vented).
        holds = [a or (v >= self.min_volume and not vp) for a, v, vp in zip(atm, vols, vapour)]
        candidates = [c for c in range(n) if holds[c] and not atm[c]]
        if m == 0 and not candidates:
            return np.array(ids, dtype=np.int64), np.zeros(n)  # no pocket live and no region to seal
        # each live pocket's volume at the last labelling, as found now: its air is shared over the
        # regions that hold it; a part that went into cavitation voids takes its share with it (lost)
        # unless it is the smaller part (a sliver), whose air the rest keeps
        into_holding = overlap[np.array(holds, dtype=bool)].sum(axis=0).tolist()
        into_vapour = overlap[np.array(vapour, dtype=bool)].sum(axis=0).tolist()
        totals = [h if v < h else h + v for h, v in zip(into_holding, into_vapour)]
        air = {pid: self.live[pid].v_atm for pid in slots}  # the air before this update
        rows = [ov[c] for c in candidates]
        cand_atm = [from_atms[c] for c in candidates]
        cand_vol = [vols[c] for c in candidates]
        # Ids: every (region, pocket) overlap, the largest first, gives the pocket's id to the region
        # holding most of it, one id a region; a region whose void was mostly atmosphere at the last
        # labelling is a new seal (a new id, counted), whatever sliver of a pocket it also holds.
        sealed_now = {c for c, row, fa in zip(candidates, rows, cand_atm) if fa > (max(row) if m else 0.0)}
        pairs = sorted(((row[k], c, slots[k]) for c, row in zip(candidates, rows) if c not in sealed_now
                        for k in range(m) if row[k] > 0), key=lambda x: (-x[0], x[1], x[2]))
        heir_of: dict[int, int] = {}  # region -> the pocket id it carries on
        carried_ids: set[int] = set()
        for _, c, pid in pairs:
            if c not in heir_of and pid not in carried_ids:
                heir_of[c] = pid
                carried_ids.add(pid)
        carried: set[int] = set()
        for c, row, fa, vol in zip(candidates, rows, cand_atm, cand_vol):
            parts = sorted(((row[k], k) for k in range(m) if row[k] > 0), key=lambda x: (x[0], slots[x[1]]),
                           reverse=True)
            v_atm = fa + sum(air[slots[k]] * o / totals[k] for o, k in parts)
            if v_atm <= 0.0:
                continue  # vapour born in the liquid
            heir = heir_of.get(c)
            if heir is None:  # sealed now, or a part split off a pocket another region carries on
                heir = self.next_id
                self.next_id += 1
                self.live[heir] = Pocket(heir, v_atm, t, v_sealed=vol, parents=tuple(slots[k] for _, k in parts))
                self.n_sealed += 1 if (c in sealed_now or not parts) else 0
            pocket = self.live[heir]
            carried.add(heir)
            pocket.v_atm, pocket.volume = v_atm, vol
            pocket.pressure = self.gauge(v_atm, vol)
            pocket.max_pressure = max(pocket.max_pressure, pocket.pressure)
            pocket.min_volume_seen = min(pocket.min_volume_seen, vol)
            ids[c], pressure[c] = heir, pocket.pressure
        for pid in [pid for pid in self.live if pid not in carried]:
            pocket = self.live.pop(pid)
            s = slots.index(pid) if pid in slots else None
            # where most of it went: a pocket (merged), the atmosphere (vented), a cavitation void
            # (vapour), or nowhere that holds air (gone)
            into = [ov[c][s] if holds[c] and ids[c] >= 0 else 0.0 for c in range(n)] if s is not None else []
            swallowed = s is not None and any(vapour[c] and ov[c][s] > 0 for c in range(n))
            if into and max(into) > 0.0:
                pocket.how_ended = "merged" if ids[into.index(max(into))] > 0 else "vented"
            else:
                pocket.how_ended = "vapour" if swallowed else "gone"
            pocket.t_ended, pocket.pressure = t, 0.0
            self.ended.append(pocket)
        return np.array(ids, dtype=np.int64), np.array(pressure, dtype=float)

    def pockets(self) -> list[Pocket]:
        """Every pocket of the run so far, live and ended, by id."""
        return sorted(self.ended + list(self.live.values()), key=lambda p: p.id)

    def table(self) -> dict[str, np.ndarray]:
        """The pockets as columns (for the HDF5 file's /air group)."""
        ps = self.pockets()
        return {"pocket_id": np.array([p.id for p in ps], dtype=np.int64),
                "t_sealed": np.array([p.t_sealed for p in ps]), "t_ended": np.array([p.t_ended for p in ps]),
                "how_ended": np.array([p.how_ended or "live" for p in ps], dtype="S8"),
                "v_sealed": np.array([p.v_sealed for p in ps]), "v_atm": np.array([p.v_atm for p in ps]),
                "min_volume": np.array([p.min_volume_seen for p in ps]),
                "max_pressure": np.array([p.max_pressure for p in ps])}
