"""The physics: designs, geometry, joints, limb types, the matrices M, K, C, modal analysis, the
coupling index theta, closed forms, kinematics, workspace, specifications and damped dynamics.

Imports numpy and scipy only (no config, rich, typer or matplotlib). Model notes: docs/model.md.
"""
