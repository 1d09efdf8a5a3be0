# The SPH solver with trapped air at v0 = 2 m/s one level finer: the ladder d0 = 0.02 / 0.01 /
# 0.005 m at alpha = +25, +35, +45 deg (wallimpact study configs/air_study_sph_fine.yaml;
# docs/trapped-air.md), where configs/air_study_sph.yaml's ladder from 0.04 m does not converge.
# Otherwise its settings.  About 40 min on 2 cores.
name: air_study_sph_fine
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
    - {angle_deg: 35, v0: 2}
    - {angle_deg: 45, v0: 2}
  refine:
    sph.d0: [0.02, 0.01, 0.005]
