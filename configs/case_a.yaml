# Case A of the paper (Table II): small payload, option b (strut length held).
name: Case A
limb: UCU               # UCU | UPS | SPU | SPS
struts: 6               # 2p, even, >= 6
geometry:
  r_b: 1.20             # lower joint circle radius, m
  r_a: 0.56             # upper joint circle radius, m (or n = r_a / r_b)
  alpha: 0.2343         # half central angle of the upper joint pairs, rad
  beta: 0.1886          # half central angle of the lower joint pairs, rad
  h: -0.16              # payload COG height above the upper joint plane, m
  constraint: fixed_L   # fixed_H (option a) | fixed_L (option b)
  L: 1.83               # strut length, m
payload:
  mass: 295.54                            # kg
  inertia: [36.7075, 40.0476, 67.1330]    # Ixx, Iyy, Izz about the COG, kg m^2
damping:
  weights: [1, 1, 1, 1, 1]   # w1..w5, N m s/rad (the paper's equal weights)
legs:
  stiffness: 2.0e6      # N/m; illustrative (the paper gives none): enables Hz and damping ratios
