# The bundled sample: a realistic noisy tactile log of a slow rocking motion.
# Geometry: cradle's substitute for the paper's lost Table I (see
# paper_case1.yaml). Sensors: 1 deg Gaussian noise, 2 % outliers of up to
# +-0.2 rad, 10 % dropouts, 0.5 mrad taxel quantization, both at 100 Hz.
arm_radius: 0.10              # m
arm_offset: [-0.60, 0.0]      # m
link_lengths: [0.80, 0.80]    # m
sensor:
  theta_std: 0.01745          # rad (1 deg)
simulation:
  duration: 5.0
  initial_theta: [2.356194490192345, 0.7853981633974483]
  theta1_rate:
    sines: [{amplitude: 0.35, frequency: 0.3, phase: 3.14159}, {amplitude: 0.1, frequency: 0.9}]
  theta2_rate:
    sines: [{amplitude: 0.4, frequency: 0.2}, {amplitude: 0.1, frequency: 1.1, phase: 1.0}]
  sensors:
    theta1: {rate: 100}
    theta2: {rate: 100}
  noise:
    theta_std: 0.01745
    taxel_pitch: 0.0005
    outlier_fraction: 0.02
    outlier_amplitude: 0.2
    dropout_fraction: 0.10
  seed: 7
