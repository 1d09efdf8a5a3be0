# The explicit VOF step at the paper's settings (configs/table1_vof_paper.yaml) with its time step's
# Courant number moved from 0.5 to 0.52 (4%), on the nine study scenes (alpha = +45, 0, -45 deg at 2,
# 4, 6 m/s).  With its twin at cfl = 0.48 beside the 10% pair (configs/vof_paper_cfl045.yaml,
# _cfl055.yaml) it tells a time-step error (a smooth change, 2.5 times smaller at 4% than at 10%)
# from a sensitivity to any small change (as large at 4% as at 10%), peak definition by definition:
#   wallimpact sweep configs/vof_paper_cfl052.yaml --out results
#   wallimpact compare results/table1_vof_paper results/vof_paper_cfl052
name: vof_paper_cfl052
fidelity: paper
solver: vof
vof:
  cfl: 0.52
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
