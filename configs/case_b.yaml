# Case B of the paper (Table III): large payload, option b (strut length held).
name: Case B
limb: UCU
struts: 6
geometry:
  r_b: 2.5170
  r_a: 2.1148
  alpha: 0.0541
  beta: 0.0454
  h: -1.772
  constraint: fixed_L
  L: 3.41
payload:
  mass: 13642
  inertia: [46477.1, 49396.1, 53865.0]
damping:
  weights: [1, 1, 1, 1, 1]
limits:                 # illustrative hardware for a machine of this size (the paper gives none)
  stroke: 0.55          # m: L +- 0.55 (about +-16 %)
  joint_angle: 0.6      # rad
  strut_diameter: 0.18  # m
specs:                  # illustrative step (e) requirements
  workspace_volume: 1.0
  excursions: {x: 0.7, y: 0.7, z: 0.55, rx: 0.3, ry: 0.3, rz: 0.35}
  condition_number: 3
  global_conditioning: 0.4
  singularity_margin: 0.5
  strut_clearance: 0.02
  frequency_spread: 2.5
  accuracy: 1.5
