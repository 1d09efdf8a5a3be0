# The paper's set-up (Viccione, Bovolin & Pugliese Carratelli, sections 2 and 4): d0 = 0.005 m
# (80,000 particles), h = 1.3 d0, c0 = 1400 m/s, delta = 0.1.  One case costs hours on 2 cores.
name: paper
solver: sph
scene:
  kind: wall_impact
  angle_deg: 0.0
  v0: 2.0
  length: 4.0
  h0: 0.5
sph:
  d0: 0.005
  h_over_d0: 1.3
  delta: 0.1
fluid:
  c0: 1400.0
run:
  t_end: 0.3
