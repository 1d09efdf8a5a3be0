# The alpha > 0 half of Table 1 with the trapped air modelled (air.model: adiabatic): the pocket
# the block seals under the overhanging wall is an adiabatic air pocket instead of a void at p = 0
# (wallimpact/air.py, docs/trapped-air.md).  Both solvers, otherwise configs/table1.yaml's
# settings, so that the two sweeps compare case by case:
#   wallimpact sweep configs/table1_air.yaml        (54 cases, about 30 min on 2 cores)
name: table1_air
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
run:
  t_end: 0.3
  stop_after_contact: 1.0
  max_density_error: 0.9
sweep:
  solver: [sph, vof]
  scene.v0: [2.0, 4.0, 6.0]
  scene.angle_deg: [45, 40, 35, 30, 25, 20, 15, 10, 5]
