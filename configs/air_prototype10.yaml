# The scale effect of the trapped air: the alpha > 0 study angles of make table1-air (+25, +35,
# +45 deg at 2, 4 and 6 m/s, both solvers, the same settings) with the atmosphere's pressure and
# the liquid's tension divided by 10.  By Froude similarity (lengths x L, velocities and times x
# sqrt(L), pressures x L) that run is the scene L = 10 times larger - a 5 m block at 6.3-19 m/s -
# in the model's units: the gravity, inertia and liquid pressures scale, the air's pressure does
# not (it is one atmosphere at both scales), so at the prototype's size it is 1/L of the model's
# in Froude units; c0 = 120 m/s of the model is then 380 m/s at the prototype.  Compare with
# wallimpact compare results/table1_air results/air_prototype10 (docs/trapped-air.md, "Scale").
# About 20 min on 2 cores.
name: air_prototype10
fidelity: fast
scene:
  kind: wall_impact
  length: 4.0
  h0: 0.5
sph:
  d0: 0.01
vof:
  dx: 0.01
  tension: 10132.5
air:
  model: adiabatic
  p_atm: 10132.5
run:
  t_end: 0.3
  stop_after_contact: 1.0
  max_density_error: 0.9
sweep:
  solver: [sph, vof]
  scene.v0: [2.0, 4.0, 6.0]
  scene.angle_deg: [45, 35, 25]
