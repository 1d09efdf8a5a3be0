# The paper's study at the paper's resolution: SPH d0 = 0.005 m (80,000 particles), VOF
# dx = 0.01 m, c0 = 1400 m/s (the paper preset).  114 cases; each SPH case costs 1.4-2.4 h
# on 2 cores (about 260,000 steps of 80,000 particles at 2.4-4.2 M particle-steps/s).
name: table1_paper
scene:
  kind: wall_impact
  length: 4.0
  h0: 0.5
fidelity: paper
run:
  t_end: 0.3
  sample_dt: 0.0001
sweep:
  solver: [sph, vof]
  scene.v0: [2.0, 4.0, 6.0]
  scene.angle_deg: [45, 40, 35, 30, 25, 20, 15, 10, 5, 0, -5, -10, -15, -20, -25, -30, -35, -40, -45]
