"""Small verification scenes shared by the tests (config trees, not files)."""


def tank(width=1.0, depth=0.5, d0=0.02, c0=30.0, t_end=1.0, solver="sph", slope_deg=None):
    """A tank at rest: floor, two side walls; probe on the floor. With slope_deg, the right wall is inclined."""
    import math

    right_top = (width, depth * 1.6)
    if slope_deg is not None:
        right_top = (width - depth * 1.6 * math.tan(math.radians(slope_deg)), depth * 1.6)
    return {
        "name": "tank",
        "solver": solver,
        "scene": {
            "kind": "custom",
            "gravity": 9.81,
            "fluid": [{"box": [0.0, 0.0, width if slope_deg is None else width - depth * math.tan(
                math.radians(slope_deg)), depth], "velocity": [0.0, 0.0]}],
            "walls": [[[0.0, depth * 1.6], [0.0, 0.0], [width, 0.0], list(right_top)]],
            "probes": [[[0.3 * width, 0.0], [0.5 * width, 0.0]]],
        },
        "fluid": {"c0": c0},
        "sph": {"d0": d0},
        "run": {"t_end": t_end, "sample_dt": 0.001},
    }


def hammer(v=0.2, c0=20.0, length=1.0, height=0.1, d0=0.01, t_end=0.09, solver="sph"):
    """A 1D liquid column in a channel touching an end wall at t = 0, moving toward it, no gravity."""
    return {
        "name": "hammer",
        "solver": solver,
        "scene": {
            "kind": "custom",
            "gravity": 0.0,
            "fluid": [{"box": [0.0, 0.0, length, height], "velocity": [v, 0.0]}],
            "walls": [[[-0.5, 0.0], [length, 0.0], [length, height], [-0.5, height]]],
            "probes": [[[length, 0.0], [length, height]]],
        },
        "fluid": {"c0": c0},
        "sph": {"d0": d0},
        "run": {"t_end": t_end, "sample_dt": 0.001},
    }
