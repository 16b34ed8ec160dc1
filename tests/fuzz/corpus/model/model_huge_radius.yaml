arm_radius: 100
arm_offset: [-0.6, 0.0]
link_lengths: [0.8, 0.8]
sensor: {theta_std: 0.01}
