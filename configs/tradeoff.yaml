# The speed-accuracy study of part 4 (wallimpact study configs/tradeoff.yaml; make study).
#
# Base: the fast preset (SPH d0 = 0.02 m, VOF dx = 0.02 m, c0 = 120 m/s, what make table1
# runs), the paper's scene, t_end = 0.3 s.  Scenes: alpha = +45, 0, -45 deg at v0 = 2 and
# 6 m/s.  Around the base, one choice at a time: the resolution ladder of each solver (three
# levels or more: the Grid Convergence Index from each three consecutive ones; the finest is
# each scene's reference), the sound speed (60 m/s = 10 x the largest v0, 240 m/s = 40 x,
# 1400 m/s: the paper's), the CFL number (half the default), the gap and the block length
# (does a shorter block give the 4 m answer?), and the smoke and standard presets.
# The end-time rule is replayed on every run's stored series (end_time_rule.csv).
#
# Cost on this 2-core machine: about 4.5 hours with --jobs 2 (docs/performance.md; the VOF
# dx = 0.005 m level alone is ~1.5 h of one core; SPH d0 = 0.005 m ~31 min a run of one core,
# ~23,000 steps of 80,000 particles; the VOF paper preset 7-13 min).  The SPH paper preset
# (d0 = 0.005 m at c0 = 1400 m/s, ~260,000 steps, 1.4-2.4 h a run) is not in the study.
name: tradeoff
fidelity: fast
scene:
  kind: wall_impact
  length: 4.0
  h0: 0.5
run:
  t_end: 0.3
  # At +45 deg, 6 m/s the VOF solver's trapped void (no air) implodes at ~0.055 s with closing
  # jets of Mach ~0.4 at this c0; two meeting compress the liquid by up to 2 u/c0 ~ 0.8
  # (measured 0.51-0.75 across the variations): the model, not a blow-up.  The guard is not
  # part of a case's identity, so raising it reruns only the cases it stopped.
  max_density_error: 0.9
study:
  solvers: [sph, vof]
  scenes:
    - {angle_deg: 45, v0: 2}
    - {angle_deg: 0, v0: 2}
    - {angle_deg: -45, v0: 2}
    - {angle_deg: 45, v0: 6}
    - {angle_deg: 0, v0: 6}
    - {angle_deg: -45, v0: 6}
  refine:
    sph.d0: [0.04, 0.02, 0.01, 0.005]
    vof.dx: [0.04, 0.02, 0.01, 0.005]
  vary:
    fluid.c0: [60, 240, 1400]
    sph.cfl: [0.125]
    vof.cfl: [0.25]
    scene.gap: [0.04]
    scene.length: [1.0, 2.0]
    fidelity: [smoke, standard]
    vof.fidelity: [paper]
