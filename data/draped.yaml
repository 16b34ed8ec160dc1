# A three-link object draped over three arms, one link with two contacts:
# the torso lies across arms 1 and 2, the thigh rests on arm 3, the shank
# hangs from the knee. On two fixed arms the torso's direction is fixed (the
# arms' common tangent): the object can only slide along them, one degree of
# freedom for three skins. Both torso skins read the same angle. The motion
# drives theta3 (the slide); theta1, theta2 follow from closure. Sensors:
# 1 deg Gaussian noise, 2 % outliers, 5 % dropouts, all at 100 Hz. cradle
# simulates it and estimates it in every mode (batch flags every row 128:
# theta1 and theta2 do not move, so their q sits at its grid's lower edge).
link_lengths: [0.90, 0.50, 0.45]   # m: torso (head to hip), thigh, shank
contacts:
  - {link: 1, side: 1, radius: 0.10}                              # arm 1 under the chest
  - {link: 1, side: 1, radius: 0.10, offset: [-0.44316, 0.07814]}  # arm 2 under the lower back
  - {link: 2, side: -1, radius: 0.10, offset: [-0.66454, -0.05427]}  # arm 3 under the thigh
sensor:
  theta_std: 0.01745          # rad (1 deg)
object:
  link_masses: [40.0, 20.0, 8.5]          # kg
  centers_of_mass: [0.40, 0.20, 0.20]     # m from each link's proximal end
simulation:
  duration: 5.0
  initial_theta: [1.3962634015954636, 1.3962634015954636, 2.530727415391778]
  theta3_rate:
    sines: [{amplitude: 0.05, frequency: 0.3}, {amplitude: 0.02, frequency: 0.8, phase: 1.0}]
  sensors:
    theta1: {rate: 100}
    theta2: {rate: 100}
    theta3: {rate: 100}
  noise:
    theta_std: 0.01745
    outlier_fraction: 0.02
    outlier_amplitude: 0.2
    dropout_fraction: 0.05
  seed: 7
