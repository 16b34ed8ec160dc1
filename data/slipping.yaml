# A scenario in which the object holds, slides and holds again at both
# contacts, and its friction agrees: each contact slides exactly while the
# friction it needs exceeds what it has. Both arms roll out and back twice
# (rate(t) = a (sin 2 pi f t - 0.5 sin 4 pi f t), f = 0.4 Hz, so
# theta - theta(0) = a (1 - cos 2 pi f t)^2 / (4 pi f): at rest near
# theta(0), quickest half-way out). The required friction mu_i, 0.621 at
# rest in the start configuration, grows with the excursion (to 2.2 and
# 1.8); the available friction is what it has when |d_i'| passes the
# 0.01 m/s slip speed threshold (to a row at 100 Hz), so the true slip
# episodes (0.22-2.28 s, 2.72-4.78 s) are the rows where the true forces
# cannot be held. Only at the turning points (1.25 s, 3.75 s) does the
# slide pause for a row, where the rates reverse. With an `object:`
# section, for `cradle estimate --forces` and `--events`.
# Geometry: cradle's substitute for the paper's lost Table I (see
# paper_case1.yaml); the masses and friction are illustrative. The masses
# are known exactly (no link_masses_std): the simulated object is the
# nominal one, so a tolerance would widen every force std for an error the
# simulation never makes.
arm_radius: 0.10              # m
arm_offset: [-0.60, 0.0]      # m
link_lengths: [0.80, 0.80]    # m
sensor:
  theta_std: 0.002            # rad
object:
  link_masses: [1.0, 1.0]     # kg
  friction: [0.63, 0.626]
slip_speed_threshold: 0.01    # m/s
simulation:
  duration: 5.0
  initial_theta: [2.356194490192345, 0.7853981633974483]
  theta1_rate:
    sines: [{amplitude: 0.4, frequency: 0.4}, {amplitude: -0.2, frequency: 0.8}]
  theta2_rate:
    sines: [{amplitude: -0.3, frequency: 0.4}, {amplitude: 0.15, frequency: 0.8}]
  sensors:
    theta1: {rate: 100}
    theta2: {rate: 100}
  noise:
    theta_std: 0.002
  seed: 3
