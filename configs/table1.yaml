# The paper's study (Viccione, Bovolin & Pugliese Carratelli, section 5, Table 1 and Figure 7):
# 19 wall angles from +45 to -45 deg every 5 deg, v0 = 2, 4, 6 m/s, both solvers: 114 cases.
#
# Default resolution (make table1): the fast preset (wallimpact/config.py FIDELITY, README
# "Fidelity presets"): SPH d0 = 0.02 m (5,000 particles; the paper: 0.005 m, 80,000), VOF
# dx = 0.02 m (the paper's Flow3D: 0.01 m), c0 = 120 m/s = 20 x the largest speed (the usual
# numerical choice; the paper: 1400 m/s), a 40 ms quasi-static window (10 h0/c0: at this c0 the
# acoustic phase rings for tens of ms), samples every 0.2 ms, and the blow-up guard raised to
# |rho/rho0 - 1| = 0.5 (at this c0 the trapped void at alpha > 0, a cavity with no air,
# implodes with compressions of 0.2-0.35, which is the model, not a blow-up); t_end = 0.3 s.
# --fidelity NAME picks another preset (paper: configs/table1_paper.yaml).
name: table1
fidelity: fast
scene:
  kind: wall_impact
  length: 4.0
  h0: 0.5
run:
  t_end: 0.3
sweep:
  solver: [sph, vof]
  scene.v0: [2.0, 4.0, 6.0]
  scene.angle_deg: [45, 40, 35, 30, 25, 20, 15, 10, 5, 0, -5, -10, -15, -20, -25, -30, -35, -40, -45]
