# The paper's study (STUDY.md sections 3-4): Rabbani & Kardehi Moghaddam (2025).
# Every field is validated by stc_mujoco/config.py; unknown keys are errors.
name: paper
description: >-
  Backstepping super-twisting SMC against feedback linearization and sliding mode
  control under the switching laws of Table 2, on the Table 1 cart-pole.

plant:                      # Table 1, unperturbed
  cart_mass: 1.0            # M, kg
  pole_mass: 0.1            # m, kg
  pole_half_length: 0.5     # L, m (pole 1 m long)
  gravity: 9.8              # m/s^2
  force_limit: null         # N; the paper has no actuator limit

reference:                  # x_d(t) = (pi/30) sin(t)
  amplitude: 0.10471975511965977
  frequency: 1.0

initial:                    # x(0) = [0.2, 0.1], cart at rest at 0
  theta: 0.2
  theta_dot: 0.1
  cart_x: 0.0
  cart_v: 0.0

horizon: 20.0               # s
physics_dt: 0.001           # s, MuJoCo step (the paper gives none)
control_dt: 0.001           # s, zero-order hold on ctrl (the paper gives none)
integrator: RK4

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

controllers: [fl, smc-sign, smc-eps-sign, smc-sat, smc-tanh, smc-tanh-delta, smc-tanh-rho,
              smc-st, bst, bst-sign, bst-corrected]
