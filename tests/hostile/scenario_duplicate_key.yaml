arm_radius: 0.1
arm_offset: [-0.6, 0.0]
link_lengths: [0.8, 0.8]
sensor: {theta_std: 0.01}
simulation:
  duration: 2
  initial_theta: [2.3, 0.8]
  theta1_rate: {constant: 0.1}
  theta2_rate: {constant: -0.1}
  noise: {outlier_fraction: 0.0, dropout_fraction: 0.1, outlier_fraction: 0.2}
