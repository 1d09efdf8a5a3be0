# The SPH solver with trapped air at alpha = +25 deg, where one run a resolution does not converge:
# the ladder d0 = 0.02 / 0.01 / 0.005 m at 2 and 6 m/s, every level also run at sph.cfl = 0.24 and
# 0.26 (the base's 0.25 moved by 4%: the same discretisation in space, a perturbation of every
# trajectory), so that each level is an ensemble of three runs and gci.csv gives each level's mean
# and spread and the GCI of the means (wallimpact study configs/air_study_sph_replicas.yaml;
# docs/trapped-air.md).  Otherwise configs/air_study_sph_fine.yaml's settings.  About 1 h on
# 2 cores.
name: air_study_sph_replicas
solver: sph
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
  solvers: [sph]
  scenes:
    - {angle_deg: 25, v0: 2}
    - {angle_deg: 25, v0: 6}
  refine:
    sph.d0: [0.02, 0.01, 0.005]
  replicas:
    sph.cfl: [0.24, 0.26]
