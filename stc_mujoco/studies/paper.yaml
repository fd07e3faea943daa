# The paper's study (docs/method.md sections 1-4): Rabbani & Kardehi Moghaddam (2025).
# Every block of a study file is shown; a field left out takes its default. Every field is
# validated (stc_mujoco/config/; the reference is docs/schema.md); unknown keys are errors.
# `stc-mujoco check studies/paper.yaml --show` prints every field with its unit and meaning.
name: paper
description: >-
  Backstepping super-twisting SMC against feedback linearization and sliding mode
  control under the switching laws of Table 2, on the Table 1 cart-pole.

plant:                      # what MuJoCo simulates: Table 1, unperturbed
  cart_mass: 1.0            # M, kg
  pole_mass: 0.1            # m, kg
  pole_half_length: 0.5     # L, m (pole 1 m long)
  gravity: 9.8              # m/s^2
  force_limit: null         # N; the paper has no actuator limit
  actuator_tau: 0.0         # s, actuator lag; the paper's actuator is ideal
  rail: null                # m, half-length of the rail; the paper's cart rolls forever

controller_model:           # what every controller's model assumes (Table 1): fixed, whatever the plant
  cart_mass: 1.0
  pole_mass: 0.1
  pole_half_length: 0.5
  gravity: 9.8

reference:                  # x_d(t) = (pi/30) sin(t)
  amplitude: 0.10471975511965977   # rad
  frequency: 1.0                   # rad/s

initial:                    # x(0) = [0.2, 0.1], cart at rest at 0
  theta: 0.2
  theta_dot: 0.1
  cart_x: 0.0
  cart_v: 0.0

horizon: 20.0               # s
physics_dt: 0.001           # s, MuJoCo step (the paper gives none)
control_dt: 0.001           # s, zero-order hold on ctrl (the paper gives none)
integrator: RK4
seed: 0                     # of the sensor noise and white disturbance (none here)

gains:
  fl:                       # Eq. 2.5: k0 = k1 = 10
    k0: 10.0
    k1: 10.0
  smc:                      # Eq. 2.8-2.10, Table 2
    lam: 5.0                # lambda
    k: 18.0
    eps: 0.01               # not given by the paper
    phi: 0.1                # paper: 0 < phi < 1
    delta: 0.5
    rho: 10.0               # paper: rho > 0
  super_twisting:           # Table 2: alpha = 2, p = 0.5, omega = 8
    alpha: 2.0
    p: 0.5
    omega: 8.0
  bst:                      # Theorem 2.2; c1, c2 not given by the paper
    c1: 5.0
    c2: 5.0
    k: 18.0                 # of the printed k sign(s) (bst-sign)
  lqr:                      # the lqr baseline (not in the paper): Q = diag, R; Bryson's rule for
    q_theta: 100.0          # 0.1 rad,
    q_theta_dot: 1.0        # 1 rad/s,
    q_x: 1.0                # 1 m,
    q_v: 1.0                # 1 m/s
    r: 1.0                  # and 1 N (docs/method.md 4.5); linear reads smc's lam, k and phi

perturbation:               # between the plant and the controller: none in the paper
  delay: 0                  # control periods
  encoder_counts: null      # counts per revolution; null = the exact angle
  rate_from: encoder        # with an encoder: the rate differenced from its counts
  noise: {theta: 0.0, theta_dot: 0.0}        # rad, rad/s (standard deviations)
  disturbance: {kind: none}                  # none, constant, step, sine, impulse or white

metrics:                    # how a run is read (docs/method.md section 5)
  band_fraction: 0.02       # "time to reach": |e| within 2 % of the amplitude to the end
  s_tol: 1.0e-4             # on the surface: |s| < 1e-4
  steady_window: 5.0        # s, the last 5 s are the steady state

# The paper's eleven, then the linear baselines linear and lqr (docs/method.md 4.5; not in the paper:
# Table 6 shows them under "ours" with no printed value, and the paper's figures leave them out).
controllers: [fl, smc-sign, smc-eps-sign, smc-sat, smc-tanh, smc-tanh-delta, smc-tanh-rho,
              smc-st, bst, bst-sign, bst-corrected, linear, lqr]
