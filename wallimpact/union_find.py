"""Union-find over an int64 parent array, for the air models' labelling of void cells into
connected regions (wallimpact/vof/kernels/air.py, wallimpact/sph/air.py).  The smaller root
becomes the parent, so a region's root is its first member in the labelling's order."""

from numba import njit

from .jit import SERIAL


@njit(**SERIAL)
def find(parent, k):
    """The root of k, compressing the path on the way."""
    root = k
    while parent[root] != root:
        root = parent[root]
    while parent[k] != root:
        nxt = parent[k]
        parent[k] = root
        k = nxt
    return root


@njit(**SERIAL)
def join(parent, a, b):
    """Merge the sets of a and b under the smaller root."""
    ra = find(parent, a)
    rb = find(parent, b)
    if ra != rb:
        if ra < rb:
            parent[rb] = ra
        else:
            parent[ra] = rb
