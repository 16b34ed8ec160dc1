# 2-degree taxels, but a reading std below their quantization alone.
arm_radius: 0.10
arm_offset: [-0.60, 0.0]
link_lengths: [0.80, 0.80]
sensor:
  theta_std: 0.005
  taxel_pitch: 0.0349
