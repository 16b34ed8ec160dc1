# A scenario in which the object slides at both contacts and then holds,
# in turn: both arms roll back and forth (rates ~ sin(2 pi 0.25 t)), so the
# slip rates (eq. 18) are well above the 0.01 m/s slip speed threshold for
# most of each 2 s half period and cross zero at t = 0, 2, 4 s. With an
# `object:` section, for `cradle estimate --forces` and `--events`.
# Geometry: cradle's substitute for the paper's lost Table I (see
# paper_case1.yaml); the masses and friction are illustrative.
arm_radius: 0.10              # m
arm_offset: [-0.60, 0.0]      # m
link_lengths: [0.80, 0.80]    # m
sensor:
  theta_std: 0.002            # rad
object:
  link_masses: [1.0, 1.0]     # kg
  friction: [0.8, 0.8]
  link_masses_std: [0.02, 0.02]
slip_speed_threshold: 0.01    # m/s
simulation:
  duration: 5.0
  initial_theta: [2.356194490192345, 0.7853981633974483]
  theta1_rate:
    sines: [{amplitude: 0.3, frequency: 0.25}]
  theta2_rate:
    sines: [{amplitude: 0.2, frequency: 0.25, phase: 3.14159265358979}]
  sensors:
    theta1: {rate: 100}
    theta2: {rate: 100}
  noise:
    theta_std: 0.002
  seed: 3
