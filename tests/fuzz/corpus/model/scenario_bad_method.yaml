arm_radius: 0.1
arm_offset: [-0.6, 0.0]
link_lengths: [0.8, 0.8]
sensor: {theta_std: 0.01}
simulation:
  duration: 1
  initial_theta: [2.356, 0.785]
  theta1_rate: {constant: -0.5}
  theta2_rate: {constant: 0.4}
  integration: {method: rk45}
