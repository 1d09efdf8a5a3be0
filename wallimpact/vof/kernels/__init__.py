"""Numba kernels of the VOF solver: arrays in, arrays out, no Python objects.

Grid conventions (shared with :mod:`wallimpact.vof.solver`):

* cells ``(i, j)``, ``0 <= i < nx`` along x, ``0 <= j < ny`` along y, square of side ``dx``;
  the lower-left corner of cell (i, j) is ``(x0 + i dx, y0 + j dx)``;
* staggered (MAC) velocities: ``u[i, j]`` (shape ``(nx+1, ny)``) on the vertical face between
  cells (i-1, j) and (i, j); ``v[i, j]`` (shape ``(nx, ny+1)``) on the horizontal face between
  (i, j-1) and (i, j).  Faces ``i = 0, nx`` / ``j = 0, ny`` are the domain edges;
* geometry as fractions (FAVOR, Hirt & Sicilian 1985): ``vol[i, j]`` the open (not solid)
  fraction of a cell's area, ``au``/``av`` the open fraction of a face's length;
* ``M`` the liquid mass of a cell (kg per metre of width), the conserved variable; ``F`` the
  liquid volume fraction of a cell's capacity ``vol_c``, derived from M
  (:func:`volume_fraction`).  Full cells (F = 1) carry the acoustic pressure; the others are
  at the void's p = 0.

Each kernel cites its source in its docstring.

What the per-step kernels' speed depends on (Numba 0.68, measured on the paper scene at
dx = 0.01 m, t = 0.06 s; results bit-identical before and after each change):

* a helper that takes arrays and branches is not free: Numba keeps reference counting of its
  array arguments on every call (60-80 ns a call, against 8 ns for the same arithmetic written
  in the loop), so the hot loops read the arrays themselves and call helpers of scalars
  (:func:`strip_area`, :func:`_normal_from`, :func:`_upwind2`);
* a signed index is wrapped around when negative (a compare and a select per read): where an
  index is known to be inside the array, reads use uint64 indices (every operand uint64:
  uint64 mixed with int64 types as float);
* unpredictable branches (signs in noisy liquid) cost more than the arithmetic they skip:
  :func:`_minmod` is two selects;
* a ``prange`` whose bound is a conditional expression is silently a plain ``range``.
"""

# The kernels by section; the driver reads them as one namespace (``from . import kernels as K``).
from .acoustic import (  # noqa: F401
    acoustic_cells,
    acoustic_faces,
    acoustic_fluxes,
    acoustic_substeps,
    copy_region,
    donor_densities,
    held_from_substeps,
    slow_tendency,
)
from .air import (  # noqa: F401
    apply_pockets,
    dry_cavities,
    label_voids,
    open_air_rows,
    open_masks,
)
from .diagnostics import (  # noqa: F401
    cell_velocity,
    region_sum,
)
from .geometry import (  # noqa: F401
    _clip_half,
    point_in_polygon,
    polygon_rect_area,
    segment_inside_length,
    solid_fractions,
)
from .momentum import (  # noqa: F401
    _grad_p,
    _minmod,
    _upwind2,
    extrapolate,
    momentum,
)
from .plic import (  # noqa: F401
    _f_or,
    _normal_from,
    _normal_mirrored,
    _normal_open,
    open_neighbours,
    plic_alpha,
    rect_area_below,
    strip_area,
    strip_area_alpha,
)
from .region import (  # noqa: F401
    _grown,
    _u_range,
    _union,
    _v_range,
    balanced_split,
    velocity_rows,
)
from .state import (  # noqa: F401
    _interior,
    damped_pressure,
    equation_of_state,
)
from .transport import (  # noqa: F401
    _face_fluxes,
    _limited,
    sweep,
    volume_fraction,
)
from .wall import (  # noqa: F401
    probe_pressure,
)
