# A person carried in two arms: four links (shank, thigh, torso, head), the
# thigh on arm 1 under the knees, the torso on arm 2 under the back, the hip
# sagging between the arms; the shank hangs from the knee, the head from the
# neck. Lengths, masses and arm radii are plausible values for an adult (the
# two shanks and thighs as one link each), not measurements. Sensors: 1 deg
# Gaussian noise, 2 % outliers, 5 % dropouts, both skins at 100 Hz; a slow
# rocking motion. cradle simulates it and estimates it in every mode.
link_lengths: [0.45, 0.45, 0.60, 0.25]   # m: shank, thigh, torso (hip to neck), head
contacts:
  - {link: 2, side: 1, radius: 0.05}                        # arm 1 under the knees
  - {link: 3, side: -1, radius: 0.05, offset: [-0.55, 0.0]}  # arm 2 under the back
sensor:
  theta_std: 0.01745          # rad (1 deg)
object:
  link_masses: [8.5, 20.0, 34.0, 5.5]      # kg
  centers_of_mass: [0.20, 0.20, 0.30, 0.12]  # m from each link's proximal end
  joint_stiffness: [0.0, 0.0, 20.0]        # N m/rad: knee frictionless, a held neck
  joint_rest_angle: [0.0, 0.0, 0.0]        # rad: head in line with the torso at rest
simulation:
  duration: 5.0
  initial_theta: [2.356194490192345, 0.7853981633974483]
  theta1_rate:
    sines: [{amplitude: 0.25, frequency: 0.3, phase: 3.14159}, {amplitude: 0.05, frequency: 0.9}]
  theta2_rate:
    sines: [{amplitude: 0.3, frequency: 0.2}, {amplitude: 0.05, frequency: 1.1, phase: 1.0}]
  sensors:
    theta1: {rate: 100}
    theta2: {rate: 100}
  noise:
    theta_std: 0.01745
    outlier_fraction: 0.02
    outlier_amplitude: 0.2
    dropout_fraction: 0.05
  seed: 11
