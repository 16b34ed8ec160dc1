# Batch segments too short to hold their overlap.
arm_radius: 0.10
arm_offset: [-0.60, 0.0]
link_lengths: [0.80, 0.80]
sensor:
  theta_std: 0.01745
estimator:
  batch_segment_samples: 500
