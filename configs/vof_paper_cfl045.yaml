# The explicit VOF step at the paper's settings (configs/table1_vof_paper.yaml) with its time step's
# Courant number moved from 0.5 to 0.45, on the nine study scenes (alpha = +45, 0, -45 deg at 2, 4,
# 6 m/s): how far each peak definition moves with the time step alone.  With its twin at
# cfl = 0.55 it is the time-step spread of the reference that
# `wallimpact compare --spread` adds to the grid band when a faster method is compared with it:
#   wallimpact sweep configs/vof_paper_cfl045.yaml --out results
#   wallimpact compare results/table1_vof_paper results/table1_vof_split \
#       --spread results/vof_paper_cfl045 --spread results/vof_paper_cfl055
name: vof_paper_cfl045
fidelity: paper
solver: vof
vof:
  cfl: 0.45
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
  scene.angle_deg: [45, 0, -45]
