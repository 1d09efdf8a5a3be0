# The SPH solver with trapped air at alpha = +25 deg, 2 and 6 m/s, one level finer than the paper's d0:
# the ladder d0 = 0.01 / 0.005 / 0.0025 m (wallimpact study configs/air_study_sph_vfine.yaml;
# docs/trapped-air.md), where configs/air_study_sph_replicas.yaml found the level means of 0.01 and
# 0.005 m apart by more than their runs' spread.  Otherwise that study's settings, so its 0.01 and
# 0.005 m runs are the same discretisation.  About 4 h on 2 cores from nothing (the 0.0025 m runs:
# 320,000 particles; 18,961 steps, 1.9 h on one thread at 6 m/s; 42,056 steps, 1.6 h on 2 threads at
# 2 m/s; each writes a checkpoint every 10 min, so the study can be stopped and resumed: the same
# command goes on).
name: air_study_sph_vfine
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
    sph.d0: [0.01, 0.005, 0.0025]
