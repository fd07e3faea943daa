"""The controllers' gains: one block per family (fl, smc, super-twisting, bst, lqr), the outer
cart-position loop, and `Gains`, which holds them with the user's own and per-controller gains."""

from __future__ import annotations

from typing import Any

from pydantic import Field, model_serializer

from stc_mujoco.config.base import Strict, _field


class FLGains(Strict):
    """Feedback linearization (Eq. 2.5): e'' + k1 e' + k0 e = 0."""

    k0: float = _field(10.0, "1/s^2", "position gain", gt=0)
    k1: float = _field(10.0, "1/s", "rate gain", gt=0)


class SMCGains(Strict):
    """Sliding mode control (Eq. 2.8-2.10, Table 2): s = e' + lam e, s' = -k psi(s)."""

    lam: float = _field(5.0, "1/s", "lambda, the surface slope", gt=0)
    k: float = _field(18.0, "rad/s^2", "switching gain", gt=0)
    eps: float = _field(0.01, "rad/s", "eps-sign: s / (|s| + eps) (the paper gives none)", gt=0)
    phi: float = _field(0.1, "rad/s", "sat: boundary layer, sat(s / phi) (paper: 0 < phi < 1)", gt=0, lt=1)
    delta: float = _field(0.5, "rad/s", "tanh-delta: tanh(s / delta)", gt=0)
    rho: float = _field(10.0, "s/rad", "tanh-rho: tanh(rho s)", gt=0)


class STGains(Strict):
    """Super-twisting term w(s) = alpha |s|^p sign(s) + z, z' = omega sign(s)."""

    alpha: float = _field(2.0, "", "proportional gain of |s|^p", gt=0)
    p: float = _field(0.5, "", "exponent of |s| (Table 2: 0.5)", gt=0, le=1)
    omega: float = _field(8.0, "rad/s^3", "integral gain: z' = omega sign(s)", gt=0)


class BSTGains(Strict):
    """Backstepping (Theorem 2.2): e1 = x_d - x1, s = c1 e1 + e1', s' = -c2 s - w(s)."""

    c1: float = _field(5.0, "1/s", "surface slope (the paper gives none)", gt=0)
    c2: float = _field(
        5.0, "1/s", "linear reaching gain (the paper gives none; with 0, bst is smc-st with lambda = c1)", ge=0
    )
    k: float = _field(18.0, "rad/s^2", "k of the printed k sign(s) law (bst-sign)", gt=0)


class LQRGains(Strict):
    """LQR (docs/method.md 4.5): Q = diag(q_theta, q_theta_dot, q_x, q_v), R = r. Defaults: Bryson's rule
    for 0.1 rad, 1 rad/s, 1 m, 1 m/s and 1 N."""

    q_theta: float = _field(100.0, "1/rad^2", "weight of the angle error", gt=0)
    q_theta_dot: float = _field(1.0, "s^2/rad^2", "weight of the rate error", ge=0)
    q_x: float = _field(1.0, "1/m^2", "weight of the cart's position error (> 0: the cart is regulated)", gt=0)
    q_v: float = _field(1.0, "s^2/m^2", "weight of the cart's velocity error", ge=0)
    r: float = _field(1.0, "1/N^2", "weight of the force", gt=0)


class OuterGains(Strict):
    """The outer cart-position loop a practitioner adds to a law that regulates only the pole (docs/method.md
    4.6): the pole's reference becomes x_d + kp (x - x_ref) + kd (x' - x_ref'), x_ref = gamma x_d the cart's
    swing on the reference (`control.lqr.cart_ratio`; 0 for a constant reference). Every built-in law but lqr
    (which regulates the cart itself) reads it; 0, 0 (the default) is no outer loop."""

    kp: float = _field(0.0, "rad/m", "pole reference per metre of cart position error (> 0 pulls the cart back)", ge=0)
    kd: float = _field(0.0, "rad s/m", "pole reference per m/s of cart velocity error", ge=0)

    @property
    def active(self) -> bool:
        return self.kp > 0 or self.kd > 0


class Gains(Strict):
    """The gains of every controller family, and of the user's own controllers."""

    fl: FLGains = FLGains()
    smc: SMCGains = SMCGains()
    super_twisting: STGains = STGains()
    bst: BSTGains = BSTGains()
    lqr: LQRGains = LQRGains()
    outer: OuterGains = Field(
        OuterGains(), description="the outer cart-position loop of the pole-only laws (0, 0: none; lqr ignores it)"
    )
    custom: dict[str, dict[str, Any]] = Field(
        {},
        description="gains of your own controllers: {module:attribute or name: {gain: value}}, checked by "
        "the controller's own gains schema",
    )

    per_controller: dict[str, dict[str, Any]] = Field(
        {},
        description="gains for one controller only, over the shared blocks: {name: {bst: {c2: 2.5}}} (a tune's "
        "tuned.yaml holds every controller's own gains this way)",
    )

    def __hash__(self) -> int:  # the mappings are hashed by their canonical text (controllers key batches)
        import json

        extra = json.dumps([self.custom, self.per_controller], sort_keys=True, default=repr)
        return hash((self.fl, self.smc, self.super_twisting, self.bst, self.lqr, self.outer, extra))

    @model_serializer(mode="wrap")
    def _dump(self, handler, info):
        # The lqr block is left out of JSON dumps (metrics.json, sweep and tune records) while it holds its
        # defaults, as every block added after the first records (`outer` here, `Study.roa`): the sweep and
        # tune databases are keyed by the sha256 of their study's dump, so writing it would make every
        # database written before it existed another sweep's (refused, not resumed), and every record
        # differ. Reading such a file back gives the defaults. lqr's own runs write its gains in full
        # (`Controller.gain_values`); the paper's study runs it (at these defaults) since issue 24.
        doc = handler(self)
        if info.mode == "json" and self.lqr == LQRGains():
            doc.pop("lqr", None)
        if info.mode == "json" and self.outer == OuterGains():  # likewise the outer loop, off by default
            doc.pop("outer", None)
        return doc

    def of(self, name: str) -> Gains:
        """The gains controller `name` runs with: the shared blocks with its `per_controller` entry over them."""
        own = self.per_controller.get(name)
        if not own:
            return self
        doc = self.model_dump()
        for block, values in own.items():
            doc[block] = {**doc[block], **values}
        doc["per_controller"] = {}
        return Gains.model_validate(doc)


GAIN_BLOCKS = tuple(n for n in Gains.model_fields if n not in ("custom", "per_controller"))  # fl, smc, ..., lqr
