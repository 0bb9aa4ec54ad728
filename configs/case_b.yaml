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
