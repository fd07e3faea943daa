"""stc-mujoco: the backstepping super-twisting cart-pole study, reproduced in MuJoCo."""

__version__ = "0.1.0"
