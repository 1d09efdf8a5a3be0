# The VOF solver with trapped air at alpha = +25 deg, 6 m/s on the ladder dx = 0.01 / 0.005 / 0.0025 m
# at vof.cfl = 0.25 (wallimpact study configs/air_study_vof_vfine_cfl025.yaml; docs/trapped-air.md,
# "One level finer at +25°").  At the default vof.cfl = 0.5 the 0.0025 m run of
# configs/air_study_vof_vfine.yaml fails the density guard in the pocket's rebound (t = 0.072 s, a
# cell at the overhanging wall beside the pocket, then in suction and breaking into bubbles); at
# 0.25 the whole ladder runs.  Otherwise that study's settings.  About 13 min on 2 cores (the
# 0.0025 m run: 2.4 million cells, 19,785 steps, 10 min on 2 threads).
name: air_study_vof_vfine_cfl025
solver: vof
fidelity: fast
scene:
  kind: wall_impact
  length: 4.0
  h0: 0.5
air:
  model: adiabatic
vof:
  cfl: 0.25
run:
  t_end: 0.3
  stop_after_contact: 1.0
  max_density_error: 0.9
study:
  solvers: [vof]
  scenes:
    - {angle_deg: 25, v0: 6}
  refine:
    vof.dx: [0.01, 0.005, 0.0025]
