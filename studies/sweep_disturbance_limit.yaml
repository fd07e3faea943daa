# Matched disturbance x actuator force limit, every controller.
# A step force on the cart from t = 2 s (outside the actuator and its limit), of growing
# amplitude, against a shrinking actuator force limit (none = the paper's unlimited
# actuator). The nominal plant is Table 1; the controllers know neither.
name: disturbance_limit
description: >-
  Step disturbance force on the cart from t = 2 s (0 to 20 N) against the actuator force
  limit (none down to 1 N), every controller, 10 s horizon.
base: paper.yaml
set:
  horizon: 10.0
  perturbation.disturbance.kind: step
  perturbation.disturbance.t0: 2.0
controllers: all
axes:
  disturbance: [0, 0.5, 1, 2, 5, 10, 20]        # N, step amplitude
  force_limit: [null, 20, 10, 5, 3, 2, 1]       # N, +-limit of the actuator
tracks:
  steady_state_error: 0.01                      # rad
