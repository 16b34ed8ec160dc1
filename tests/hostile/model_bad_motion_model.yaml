# The estimator's motion model misspelled.
arm_radius: 0.10
arm_offset: [-0.60, 0.0]
link_lengths: [0.80, 0.80]
sensor:
  theta_std: 0.01745
estimator:
  motion_model: constant-jerk
