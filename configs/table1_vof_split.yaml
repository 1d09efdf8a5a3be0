# The VOF half of Table 1 at the paper's settings (dx = 0.01 m, c0 = 1400 m/s, no air), as
# configs/table1_vof_paper.yaml, with the split-explicit step: the PLIC geometry, the advection and
# the velocity extension once per advective step, the pressure, the mass fluxes and the equation of
# state on vof.substeps acoustic substeps (docs/solvers/vof.md).  Compared case by case with the
# explicit step's results and their GCI band:
#   wallimpact sweep configs/table1_vof_split.yaml --uncertainty results/impact_stage/gci.csv
#   wallimpact compare results/table1_vof_paper results/table1_vof_split
name: table1_vof_split
fidelity: paper
solver: vof
vof:
  pressure: split
  substeps: 8
scene:
  kind: wall_impact
  length: 4.0
  h0: 0.5
air:
  model: none
run:
  t_end: 0.3
  stop_after_contact: 0.8
  # At alpha > 0 the air-free void implodes (the model, not a blow-up: configs/tradeoff.yaml).
  max_density_error: 0.9
sweep:
  scene.v0: [2.0, 4.0, 6.0]
  scene.angle_deg: [45, 40, 35, 30, 25, 20, 15, 10, 5, 0, -5, -10, -15, -20, -25, -30, -35, -40, -45]
