arm_radius: 0.1
arm_offset: [-0.6, 0.0]
link_lengths: [0.1, 0.1]
sensor: {theta_std: 0.01}
