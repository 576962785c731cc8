"""Simulate, adaptation: what an adaptive law estimates (``--adapt``), as the runtime's
Gamma and bounds.

An adaptive law's estimate theta_hat has every standard parameter of the arm
(ctgen.dynamics.regressor: 10 per body, then fv, fc, Ia per joint), and starts at the
controller's model. ``adaptation.adapt`` says which entries move: the others get gamma 0
and stay at the model's values. Names:

- ``payload``: the ten parameters of the payload's body (the spec's payload body, else the
  last moving body), where a changed tool shows; ``payload.mass`` (its m),
  ``payload.com`` (its first moments m c) and ``payload.inertia`` (its six inertias about
  the body frame's origin) are parts of it;
- an entry of theta by its name (``m3``, ``mx3``, ``fv2``: the header's <R>_THETA_NAMES);
- ``base``: every entry. Only the base parameters act on the torque (Yr theta = Yr_b beta),
  so this adapts every base parameter, with the gain K Gamma K^T on beta = K theta.

``NAME=LO:HI`` bounds ``payload.mass`` (the payload's own mass, kg: the body's m less the
controller's payload, plus LO or HI) or a single entry (its own unit); the runtime keeps the
estimate inside by projection. The model's value must lie within the bounds (the estimate
starts there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ctgen.common.errors import OptionError
from ctgen.dynamics.regressor import BODY_FIELDS, length_powers, standard_names
from ctgen.simulate.example import adaptive_defaults

#: The field of the options these errors name.
FIELD = "adaptation.adapt"
#: What adapts when the options do not say: the payload body's ten parameters.
DEFAULT = "payload"
#: The payload body's parameters each group name stands for.
GROUPS = {"payload": BODY_FIELDS, "payload.mass": ("m",), "payload.com": ("mx", "my", "mz"),
          "payload.inertia": BODY_FIELDS[4:]}


@dataclass(frozen=True)
class Resolved:
    """``adapt`` resolved for one arm.

    Attributes
    ----------
    mask : tuple of bool
        Per entry of theta_hat, whether it adapts.
    lower, upper : tuple of float
        Per entry, the bounds (+-inf for none).
    """

    mask: tuple
    lower: tuple
    upper: tuple

    def gamma(self, gamma: list | None, unit_scaled: bool = False) -> list:
        """The diagonal of Gamma: ``gamma`` (one value or one per entry; None: ctgen_sim's
        default, :func:`default_gamma`) where an entry adapts, 0 elsewhere."""
        values = default_gamma(len(self.mask) // 13, unit_scaled) if gamma is None else list(gamma)
        values = values * len(self.mask) if len(values) == 1 else values
        return [float(g) if adapts else 0.0 for g, adapts in zip(values, self.mask)]


def default_gamma(n: int, unit_scaled: bool) -> list[float]:
    """ctgen_sim's default Gamma (runtime_c/ctgen_defaults.h): one value for every entry
    (slotine_li), or for an adaptive computed torque (``unit_scaled``) CT_GAMMA CT_LENGTH^(2 k)
    for an entry of unit kg m^k."""
    defaults = adaptive_defaults()
    if not unit_scaled:
        return [defaults["gamma"]]
    return [defaults["ct_gamma"] * defaults["ct_length"] ** (2 * k) for k in length_powers(n)]


def _bounds(name: str, text: str) -> tuple[float, float]:
    low, colon, high = text.partition(":")
    try:
        lo, hi = float(low), float(high)
    except ValueError:
        lo = hi = math.nan
    if not colon or not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise OptionError(FIELD, f"{name}={text}: bounds are LO:HI, two finite numbers with LO <= HI")
    return lo, hi


def parse(text: str) -> list[tuple[str, tuple[float, float] | None]]:
    """``payload.mass=0:5,payload.com`` as [(name, (lo, hi) or None), ...]."""
    out = []
    for item in text.split(","):
        name, equals, bounds = item.strip().partition("=")
        if not name:
            raise OptionError(FIELD, f"an empty name in {text!r}")
        out.append((name, _bounds(name, bounds) if equals else None))
    return out


def resolve(text: str | None, nq: int, payload_body: int, theta0, payload_mass: float) -> Resolved:
    """The entries ``text`` adapts and their bounds, for an arm of ``nq`` joints.

    Parameters
    ----------
    text : str or None
        ``adaptation.adapt``; None: DEFAULT.
    payload_body : int
        0-based index of the payload's body.
    theta0 : sequence of float, length 13 nq
        The controller's model, where the estimate starts (``<r>_theta``).
    payload_mass : float
        The controller model's payload mass (kg; 0 without one), which ``payload.mass``
        bounds are relative to.

    Raises
    ------
    OptionError
        Naming ``adaptation.adapt``: an unknown name (with the known ones), bounds on a group,
        or a model value outside its bounds.
    """
    names = standard_names(nq)
    index = {name: k for k, name in enumerate(names)}
    width = len(BODY_FIELDS)
    mask, lower, upper = [False] * len(names), [-math.inf] * len(names), [math.inf] * len(names)
    for name, bounds in parse(text or DEFAULT):
        if name == "base":
            chosen = list(range(len(names)))
        elif name in GROUPS:
            chosen = [payload_body * width + BODY_FIELDS.index(f) for f in GROUPS[name]]
        elif name in index:
            chosen = [index[name]]
        else:
            raise OptionError(FIELD, f"nothing called {name!r} adapts (known: base, {', '.join(GROUPS)}, or an "
                                     f"entry of theta: {names[0]}, {names[1]}, ..., {names[-1]})")
        for k in chosen:
            mask[k] = True
        if bounds is None:
            continue
        if len(chosen) != 1:
            raise OptionError(FIELD, f"{name} has {len(chosen)} entries: bounds go on payload.mass or on one "
                                     "entry of theta")
        k = chosen[0]
        offset = theta0[k] - payload_mass if name == "payload.mass" else 0.0
        start = theta0[k] - offset
        if not bounds[0] <= start <= bounds[1]:
            raise OptionError(FIELD, f"{name}={bounds[0]:g}:{bounds[1]:g}: the controller's model has {name} = "
                                     f"{start:.6g}, where the estimate starts; the bounds must contain it")
        lower[k], upper[k] = max(lower[k], bounds[0] + offset), min(upper[k], bounds[1] + offset)
    return Resolved(tuple(mask), tuple(lower), tuple(upper))
