# The SPH solver with trapped air: is its alpha > 0 impact-stage peak converged?
# (wallimpact study configs/air_study_sph.yaml; docs/trapped-air.md.)  air.model: adiabatic at
# alpha = +25, +35, +45 deg and v0 = 2 and 6 m/s, the scenes of configs/air_study.yaml (the VOF's),
# on the particle-spacing ladder of configs/impact_stage.yaml (0.04 / 0.02 / 0.01 m), so that the
# GCI at 0.01 m compares with the SPH's without air there.  About 6 min on 2 cores.
name: air_study_sph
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
    - {angle_deg: 25, v0: 6}
    - {angle_deg: 35, v0: 6}
    - {angle_deg: 45, v0: 6}
  refine:
    sph.d0: [0.04, 0.02, 0.01]
