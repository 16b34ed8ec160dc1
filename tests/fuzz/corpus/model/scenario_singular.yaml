arm_radius: 0.1
arm_offset: [-0.6, 0.0]
link_lengths: [15, 15]
sensor: {theta_std: 0.01}
min_abs_sin: 0.1
simulation:
  duration: 3
  initial_theta: [2.3, 0.8]
  theta1_rate: {constant: 0}
  theta2_rate: {constant: -1}
