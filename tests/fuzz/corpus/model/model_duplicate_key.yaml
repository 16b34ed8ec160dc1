arm_radius: 0.1
arm_offset: [-0.6, 0.0]
link_lengths: [0.8, 0.8]
sensor:
  theta_std: 0.01
  theta_std: 0.5
