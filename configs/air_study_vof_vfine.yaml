# The VOF solver with trapped air at alpha = +25 deg one level finer: the ladder dx = 0.01 / 0.005 /
# 0.0025 m at 2 and 6 m/s (wallimpact study configs/air_study_vof_vfine.yaml; docs/trapped-air.md),
# where configs/air_study_vof_replicas.yaml found the quasi-static peak at 6 m/s rising by 7.7% from
# 0.01 to 0.005 m, outside its runs' spread.  Otherwise that study's settings, so its 0.01 and
# 0.005 m runs are the same discretisation.  About 40 min on one core (the 0.0025 m runs: 0.7 and
# 2.4 million cells).
name: air_study_vof_vfine
solver: vof
fidelity: fast
scene:
  kind: wall_impact
  length: 4.0
  h0: 0.5
air:
  model: adiabatic
run:
  t_end: 0.3
  stop_after_contact: 1.0
  max_density_error: 0.9
study:
  solvers: [vof]
  scenes:
    - {angle_deg: 25, v0: 2}
    - {angle_deg: 25, v0: 6}
  refine:
    vof.dx: [0.01, 0.005, 0.0025]
