"""Stage 4: inverse methods on a clip, as OpenSim keeps them apart from forward control.

``static_optimization`` solves muscle activations frame by frame (``qp``, ``frame_balance``,
``foot_contact``, ``smoothing``, ``activation``), ``residual_reduction`` moves the root's
trajectory within bounds so that the ground can carry the motion (RRA-like; ``root_problem``,
``com_adjustment``), ``joint_loads`` splits the joint torques; ``stage.run(config)`` is what
``ostrich-static-opt`` calls."""
