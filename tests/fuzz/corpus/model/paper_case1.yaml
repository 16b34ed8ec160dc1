# Case 1 (Fig. 4): rolling at the right arm only, theta1_dot = -30 deg/s, theta2_dot = 0.
# The paper's Table I (its simulation parameters) is lost. The geometry below
# is cradle's SUBSTITUTE for it, not the paper's values: it keeps
# |sin(theta2 - theta1)| >= 0.30 and l_i within (0.02, 0.54) m in all four
# paper cases over 1 s. Noise-free, as in the paper.
arm_radius: 0.10              # m, r_a
arm_offset: [-0.60, 0.0]      # m, left-arm centre minus right-arm centre
link_lengths: [0.80, 0.80]    # m, a1, a2
sensor:
  theta_std: 0.001            # rad, nominal noise assumed by estimators
simulation:
  duration: 1.0               # s
  initial_theta: [2.356194490192345, 0.7853981633974483]   # rad, (135 deg, 45 deg)
  theta1_rate: {constant: -0.5235987755982988}   # rad/s
  theta2_rate: {constant: 0.0}   # rad/s
  sensors:
    theta1: {rate: 100}
    theta2: {rate: 100}
  noise: {theta_std: 0.0}
  seed: 1
