# Velocity case (Fig. 7): theta1_dot = -1.5 t rad/s, theta2_dot = t rad/s,
# angles integrated by forward Euler with dt = 0.01 s, arms at rest.
# The paper's Table I is lost. The geometry below is cradle's SUBSTITUTE for
# it, not the paper's values (see paper_case1.yaml). Noise-free, as in the paper.
arm_radius: 0.10
arm_offset: [-0.60, 0.0]
link_lengths: [0.80, 0.80]
sensor:
  theta_std: 0.001
simulation:
  duration: 1.0
  initial_theta: [2.356194490192345, 0.7853981633974483]
  theta1_rate: {slope: -1.5}
  theta2_rate: {slope: 1.0}
  integration: {method: euler, step: 0.01}
  sensors:
    theta1: {rate: 100}
    theta2: {rate: 100}
  noise: {theta_std: 0.0}
  seed: 1
