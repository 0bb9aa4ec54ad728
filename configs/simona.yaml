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
