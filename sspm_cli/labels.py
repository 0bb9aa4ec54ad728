"""Names every layer shares: the task-space axes, the modes, the joint parts and the units of the
design parameters. Data only (no imports), so that the model, the reports and the tables all use one
definition of each."""

#: Task-space (twist and pose) components, in the order of every 6-vector and 6 x 6 matrix.
AXES = ("x", "y", "z", "rx", "ry", "rz")

#: The six modes in the paper's order: the symmetry blocks {rz}, {y, rx}, {z}, {x, ry}.
MODE_LABELS = ("yaw", "y-rx 1", "y-rx 2", "heave", "x-ry 1", "x-ry 2")

#: The five joint parts in the order of the weights w1..w5 (eq. 23).
PARTS = ("cd1", "cd2", "cu1", "cu2", "cr")
PART_NAMES = {
    "cd1": "lower U, axis 1",
    "cd2": "lower U, axis 2",
    "cu1": "upper U, axis 1",
    "cu2": "upper U, axis 2",
    "cr": "strut spin",
}

#: The unit of each design parameter and pose coordinate, as plain text ("" for a dimensionless one);
#: ``inertia`` is each of Ixx, Iyy, Izz (a ``tolerance:`` key).
UNITS = {"n": "", "r_a": "m", "r_b": "m", "alpha": "rad", "beta": "rad", "h": "m", "H": "m", "L": "m",
         "mass": "kg", "inertia": "kg m^2", "Ixx": "kg m^2", "Iyy": "kg m^2", "Izz": "kg m^2",
         "x": "m", "y": "m", "z": "m", "rx": "rad", "ry": "rad", "rz": "rad"}
