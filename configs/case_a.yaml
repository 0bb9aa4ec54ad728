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
limits:                 # illustrative hardware for a machine of this size (the paper gives none)
  stroke: 0.30          # m: strut length L +- 0.30 (about +-16 %); or [min, max] in m
  joint_angle: 0.6      # rad: max deflection of any U joint from its neutral direction
  strut_diameter: 0.10  # m, for strut-to-strut interference
  characteristic_length: null   # m, L_c of the homogenised Jacobian (null: r_a)
specs:                  # illustrative step (e) requirements; each optional
  workspace_volume: 0.25         # m^3, constant-orientation translational workspace, at least
  excursions: {x: 0.45, y: 0.45, z: 0.25, rx: 0.45, ry: 0.45, rz: 0.7}   # m, rad, at least
  condition_number: 5            # homogenised Jacobian at neutral, at most
  global_conditioning: 0.2       # mean of 1/cond over the workspace, at least
  singularity_margin: 0.2        # min sigma_min(J_h) over the workspace, at least
  strut_clearance: 0.05          # m, min strut centre-line distance minus diameter, at least
  frequency_spread: 5            # omega_max / omega_min, at most
  accuracy: 2.5                  # max singular value of J_h^-1 at neutral, at most
