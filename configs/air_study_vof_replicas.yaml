# The VOF solver with trapped air at alpha = +25 deg, where the quasi-static peak's three levels do
# not converge monotonically: the ladder dx = 0.02 / 0.01 / 0.005 m at 2 and 6 m/s, every level
# also run at vof.cfl = 0.48 and 0.52 (the base's 0.5 moved by 4%, as make vof-cfl-spread does for
# Table 1), so that each level is an ensemble of three runs and gci.csv gives each level's mean and
# spread and the GCI of the means (wallimpact study configs/air_study_vof_replicas.yaml;
# docs/trapped-air.md).  Otherwise configs/air_study.yaml's settings.  About 10 min on 2 cores.
name: air_study_vof_replicas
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
    vof.dx: [0.02, 0.01, 0.005]
  replicas:
    vof.cfl: [0.48, 0.52]
