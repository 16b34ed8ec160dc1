# A second realistic noisy log: asynchronous sensors (theta1 at 100 Hz,
# theta2 at 60 Hz starting 5 ms later) and arms moving relative to each other
# (the logged x_rl, y_rl columns). Geometry: cradle's substitute for the
# paper's lost Table I (see paper_case1.yaml).
arm_radius: 0.10
arm_offset: [-0.60, 0.0]
link_lengths: [0.80, 0.80]
sensor:
  theta_std: 0.00873          # rad (0.5 deg)
simulation:
  duration: 4.0
  initial_theta: [2.356194490192345, 0.7853981633974483]
  theta1_rate:
    sines: [{amplitude: 0.4, frequency: 0.25, phase: 3.14159}]
  theta2_rate:
    sines: [{amplitude: 0.5, frequency: 0.3}]
  arm_offset_rate:
    x: {sines: [{amplitude: 0.03, frequency: 0.5}]}
    y: {sines: [{amplitude: 0.02, frequency: 0.4, phase: 1.5}]}
  sensors:
    theta1: {rate: 100}
    theta2: {rate: 60, time_offset: 0.005}
  noise:
    theta_std: 0.00873
    outlier_fraction: 0.01
    dropout_fraction: 0.05
  seed: 11
