# The quick-start case (make run): the paper's scene (section 4) at the mission's example,
# alpha = -30 deg, v0 = 4 m/s, with the paper's physics (c0 = 1400 m/s, delta-SPH, h = 1.3 d0)
# but 4x coarser particles (d0 = 0.02 m, 5,000 particles instead of 80,000) so that it runs
# in a few minutes on 2 cores.  The paper's resolution is configs/paper.yaml.
name: quickstart
solver: sph
scene:
  kind: wall_impact
  angle_deg: -30.0
  v0: 4.0
sph:
  d0: 0.02
run:
  t_end: 0.3
