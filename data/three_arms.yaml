# A three-link object on three arms, each link on one arm: the middle link
# lies across the top of arm 2, the outer links rise to arms 1 and 3 on
# either side (a lopsided U: in a symmetric one the middle link's tilt is
# not fixed to first order by the outer angles). Three angles for two degrees of freedom: the motion
# drives theta1 and theta3, theta2 follows from closure, so the three skins
# over-determine the object. Sensors: 1 deg Gaussian noise, 2 % outliers,
# 5 % dropouts, all at 100 Hz; a slow rocking motion. cradle simulates it
# and estimates it in every mode.
link_lengths: [0.60, 0.40, 0.60]   # m
contacts:
  - {link: 1, side: 1, radius: 0.10}
  - {link: 2, side: 1, radius: 0.10, offset: [-0.50, -0.31]}
  - {link: 3, side: -1, radius: 0.10, offset: [-0.99, -0.02]}
sensor:
  theta_std: 0.01745          # rad (1 deg)
simulation:
  duration: 5.0
  initial_theta: [2.356194490192345, 1.7453292519943298, 0.6108652381980155]
  theta1_rate:
    sines: [{amplitude: 0.15, frequency: 0.3}]
  theta3_rate:
    sines: [{amplitude: 0.15, frequency: 0.3}, {amplitude: 0.05, frequency: 0.7}]
  sensors:
    theta1: {rate: 100}
    theta2: {rate: 100}
    theta3: {rate: 100}
  noise:
    theta_std: 0.01745
    outlier_fraction: 0.02
    outlier_amplitude: 0.2
    dropout_fraction: 0.05
  seed: 5
