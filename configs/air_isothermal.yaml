# The air's thermodynamics: the alpha > 0 study angles of make table1-air (+25, +35, +45 deg at 2,
# 4 and 6 m/s, both solvers, the same settings) with isothermal air (air.gamma = 1) instead of
# adiabatic (1.4): how much the pocket's load rests on the model's assumption of no heat exchange
# with the water (the two bound the real, polytropic, pocket).  Compare with
# wallimpact compare results/table1_air results/air_isothermal (docs/trapped-air.md, "Scale").
# About 20 min on 2 cores.
name: air_isothermal
fidelity: fast
scene:
  kind: wall_impact
  length: 4.0
  h0: 0.5
sph:
  d0: 0.01
vof:
  dx: 0.01
air:
  model: adiabatic
  gamma: 1.0
run:
  t_end: 0.3
  stop_after_contact: 1.0
  max_density_error: 0.9
sweep:
  solver: [sph, vof]
  scene.v0: [2.0, 4.0, 6.0]
  scene.angle_deg: [45, 35, 25]
