# The paper's Figure 5: pressure fields of both solvers at v0 = 2 m/s, alpha = 45 deg, at some
# instants (make figures draws results/figure5/figure5.png with wallimpact frames).
# Resolution as configs/table1.yaml (SPH d0 = 0.02 m, VOF dx = 0.02 m, c0 = 120 m/s), with a
# field snapshot every 0.01 s.
name: figure5
scene:
  kind: wall_impact
  angle_deg: 45.0
  v0: 2.0
fluid:
  c0: 120.0
sph:
  d0: 0.02
vof:
  dx: 0.02
probes:
  spacing: 0.01
  qs_window: 0.02
run:
  t_end: 0.3
  sample_dt: 0.0002
  snapshot_dt: 0.01
  max_density_error: 0.5
sweep:
  solver: [sph, vof]
