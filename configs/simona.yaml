# The Delft SIMONA motion system (Table I of the paper), option a (joint-plane height held).
# Ixx = Iyy: the (y, rx) and (x, ry) modes are degenerate; sspm uses the symmetry-adapted basis.
name: SIMONA
limb: UCU
struts: 6
geometry:
  r_b: 1.65
  r_a: 1.60
  alpha: 0.0625
  beta: 0.1828
  h: -0.23
  constraint: fixed_H
  H: 2.20
payload:
  mass: 2600
  inertia: [2300, 2300, 3800]
damping:
  weights: [1, 1, 1, 1, 1]
limits:                 # illustrative hardware (not SIMONA's data sheet)
  stroke: 0.45          # m: L +- 0.45 (about +-18 %)
  joint_angle: 0.6      # rad
  strut_diameter: 0.15  # m
specs:                  # illustrative step (e) requirements
  workspace_volume: 0.8
  excursions: {x: 0.6, y: 0.6, z: 0.4, rx: 0.3, ry: 0.3, rz: 0.45}
  condition_number: 3
  global_conditioning: 0.3
  singularity_margin: 0.4
  strut_clearance: 0.02
  frequency_spread: 3.5
  accuracy: 1.5
