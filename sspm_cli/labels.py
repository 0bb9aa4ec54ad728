"""Names every layer shares: the task-space axes, the modes and the joint parts. Data only (no
imports), so that the model, the reports and the tables all use one definition of each."""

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
