arm_radius: 0.1
arm_offset: [-0.6, 0.0]
link_lengths: [0.8, 0.8]
sensor: {theta_std: 0.01}
object:
  link_masses: [1.0, 1.0]
  centers_of_mass: [0.4, 0.95]
