"""The finite-volume compressible-acoustic VOF solver (cut-cell walls, PLIC transport)."""
