"""Interval arithmetic and second-order Taylor models on CasADi SX graphs (ctgen.robustness.interval):
every operation against its closed form, enclosures against casadi's own values at random points
of the box (small graphs and a real linearisation), exact rational arithmetic for the rounding,
and an operation the evaluator does not know."""

from __future__ import annotations

import math
from fractions import Fraction

import casadi as ca
import numpy as np
import pytest

from ctgen.robustness import interval as iv

#: An enclosure of a closed form is tight to rounding: a few ulps of the largest number involved.
TIGHT = 1e-12
#: Random points per box in the containment checks.
POINTS = 400
#: The checks' own evaluation of a point (casadi's, and a model's polynomial in double) rounds
#: too: a few ulps of the value (the enclosures' rounding is checked exactly, with fractions).
OWN_ROUNDING = 1e-14


def _one(op, *intervals):
    """The interval result of ``op`` on scalar intervals [(lo, hi), ...] as floats."""
    out = op(*(iv.pair([lo], [hi]) for lo, hi in intervals))
    return float(out[0, 0]), float(out[1, 0])


def _tight(result, expected):
    lo, hi = result
    e_lo, e_hi = expected
    scale = 1 + max(abs(e_lo), abs(e_hi))
    assert lo <= e_lo and e_hi <= hi, (result, expected)
    assert e_lo - lo < TIGHT * scale and hi - e_hi < TIGHT * scale, (result, expected)


@pytest.mark.parametrize("op, operands, expected", [
    (iv.add, [(1, 2), (3, 5)], (4, 7)),
    (iv.sub, [(1, 2), (3, 5)], (-4, -1)),
    (iv.mul, [(1, 2), (3, 4)], (3, 8)),
    (iv.mul, [(-1, 2), (-3, 4)], (-6, 8)),
    (iv.mul, [(-2, -1), (3, 4)], (-8, -3)),
    (iv.div, [(1, 2), (4, 8)], (0.125, 0.5)),
    (iv.div, [(-1, 2), (-8, -4)], (-0.5, 0.25)),
    (iv.neg, [(1, 3)], (-3, -1)),
    (iv.twice, [(-1, 3)], (-2, 6)),
    (iv.sq, [(-2, 1)], (0, 4)),
    (iv.sq, [(-3, -2)], (4, 9)),
    (iv.sqrt, [(4, 9)], (2, 3)),
    (iv.inv, [(2, 4)], (0.25, 0.5)),
    (iv.fabs, [(-3, 1)], (0, 3)),
    (iv.fabs, [(-3, -1)], (1, 3)),
    (iv.exp, [(0, 1)], (1, math.e)),
    (iv.log, [(1, math.e)], (0, 1)),
    (iv.sin, [(0.1, 0.2)], (math.sin(0.1), math.sin(0.2))),
    (iv.sin, [(0, math.pi)], (0, 1)),  # holds the maximum at pi/2
    (iv.sin, [(3, 7)], (-1, math.sin(7))),  # holds the minimum at 3 pi/2
    (iv.cos, [(0.1, 0.2)], (math.cos(0.2), math.cos(0.1))),
    (iv.cos, [(-1, 4)], (-1, 1)),
    (iv.cos, [(0, 100)], (-1, 1)),
    (iv.fmin, [(1, 3), (2, 4)], (1, 3)),
    (iv.fmax, [(1, 3), (2, 4)], (2, 4)),
])
def test_each_operation_is_its_closed_form_rounded_outwards(op, operands, expected):
    _tight(_one(op, *operands), expected)


def test_a_division_by_an_interval_holding_zero_bounds_nothing():
    assert _one(iv.div, (1, 2), (-1, 1)) == (-math.inf, math.inf)
    assert _one(iv.inv, (0, 1)) == (-math.inf, math.inf)


def test_outward_rounding_contains_the_exact_rational_result():
    # 0.1 + 0.2 and 0.1 * 3 are not doubles: the exact sums and products of the doubles must lie inside
    rng = np.random.default_rng(5)
    a, b = rng.uniform(-10, 10, 200), rng.uniform(-10, 10, 200)
    for op, exact in ((iv.add, lambda x, y: x + y), (iv.sub, lambda x, y: x - y),
                      (iv.mul, lambda x, y: x * y), (iv.div, lambda x, y: x / y)):
        out = op(iv.pair(a, a), iv.pair(b, b))
        for k in range(len(a)):
            value = exact(Fraction(float(a[k])), Fraction(float(b[k])))
            assert Fraction(float(out[0, k])) <= value <= Fraction(float(out[1, k]))
            assert out[0, k] < out[1, k]  # moved off the rounded result, both ways


def _every_operation():
    """A small graph with every operation the evaluator has, and its input box."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    outputs = [x + y, x - y, x * y, x / y, -x, 2 * x, x * x, ca.sqrt(y), 1 / y, ca.fabs(x),
               ca.exp(x), ca.log(y), ca.sin(3 * x), ca.cos(3 * x), ca.fmin(x, y), ca.fmax(x, y),
               ca.sin(x) * y / (1 + x * x) - ca.sqrt(y + x * x) * ca.cos(y)]
    return ca.Function("every", [x, y], [ca.vertcat(*outputs)]), (np.array([-0.7, 0.8]), np.array([0.4, 1.9]))


def test_the_graph_uses_every_operation():
    f, _ = _every_operation()
    used = {f.instruction_id(k) for k in range(f.n_instructions())} - {ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT}
    assert used == set(iv.OPERATIONS) - {ca.OP_ASSIGN}  # casadi emits no ASSIGN for an SX graph


def _random_points(low, high, count, rng):
    return low + (high - low) * rng.uniform(0, 1, (count, len(low)))


def test_enclosures_contain_casadi_values_at_random_points():
    f, (low, high) = _every_operation()
    program = iv.Program.of(f)
    rng = np.random.default_rng(2)
    for width in (1.0, 0.1, 1e-3):
        centre = _random_points(low, high, 50, rng)
        mapped = f.map(40)
        lo = np.maximum(centre - width / 2, low)
        hi = np.minimum(centre + width / 2, high)
        out_lo, out_hi = iv.enclose(program, [lo[:, :1], lo[:, 1:]], [hi[:, :1], hi[:, 1:]])
        for b in range(len(centre)):
            points = _random_points(lo[b], hi[b], 40, rng)
            values = np.array(mapped(points[:, 0], points[:, 1])).T
            assert np.all(values >= out_lo[0][b] - 0.0) and np.all(values <= out_hi[0][b]), (lo[b], hi[b])


def _model_inputs(centres, radii, layout):
    """Taylor models x_i = c_i + r_i eps_i of independent inputs, one symbol each: (B, 1, K) per input."""
    out = []
    for i, (c, r) in enumerate(zip(centres, radii)):
        model = np.zeros((len(c), 1, layout.rows))
        model[:, 0, 0] = c
        model[:, 0, 1 + i] = r
        out.append(model)
    return out


def _polynomial(model, eps, layout):
    """The model's polynomial at eps (count, m) for one box: (count,) values."""
    value = model[0] + eps @ model[layout.linear]
    for row, (i, j) in zip(range(layout.quadratic.start, layout.quadratic.stop), layout.pairs):
        value = value + model[row] * eps[:, i] * eps[:, j]
    return value


def test_taylor_models_contain_casadi_values_and_their_bound_shrinks_as_the_cube():
    f, (low, high) = _every_operation()
    program = iv.Program.of(f)
    layout = iv.layout(2)
    rng = np.random.default_rng(3)
    centre = _random_points(low + 0.1, high - 0.1, 30, rng)
    bounds = []
    mapped = f.map(POINTS)
    for r in (0.05, 0.025):
        radii = np.full((2, len(centre)), r)
        models = iv.enclose_models(program, _model_inputs(centre.T, radii, layout))[0]  # (B, E, K)
        for b in range(len(centre)):
            eps = rng.uniform(-1, 1, (POINTS, 2))
            points = centre[b] + r * eps
            values = np.array(mapped(points[:, 0], points[:, 1])).T  # (POINTS, E)
            for e in range(values.shape[1]):
                gap = np.abs(values[:, e] - _polynomial(models[b, e], eps, layout))
                allowed = models[b, e, -1] + OWN_ROUNDING * (1 + np.abs(values[:, e]))
                assert np.all(gap <= allowed), (e, gap.max(), models[b, e, -1])
        bounds.append(np.median(models[..., -1], axis=0))
    # the smooth outputs' remainders are third order: halving the box divides them by about 8
    smooth = [0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 12, 13, 16]
    ratio = bounds[0][smooth] / np.maximum(bounds[1][smooth], 1e-300)
    assert np.all((ratio > 5) | (bounds[0][smooth] < 1e-13)), ratio


def test_taylor_model_of_a_product_is_the_exact_quadratic():
    # (1 + 2 e1)(3 - e1 + 4 e2) = 3 + 5 e1 + 4 e2 - 2 e1^2 + 8 e1 e2, by hand; the bound is rounding only
    layout = iv.layout(2)
    x, y = np.zeros((layout.rows, 1)), np.zeros((layout.rows, 1))
    x[0], x[1] = 1, 2
    y[0], y[1], y[2] = 3, -1, 4
    z = iv.model_mul(x, y)[:, 0]
    assert z[:3].tolist() == [3, 5, 4]
    assert dict(zip(layout.pairs, z[layout.quadratic])) == {(0, 0): -2, (0, 1): 8, (1, 1): 0}
    assert 0 < z[-1] < 1e-13
    # x - x is 0 to rounding (no dependency problem), where intervals give [-4, 4]
    assert np.abs(iv.model_sub(x, x)[:-1]).max() == 0 and iv.model_sub(x, x)[-1, 0] < 1e-300
    assert iv.sub(iv.pair([-1], [3]), iv.pair([-1], [3]))[:, 0].tolist() == pytest.approx([-4, 4])


@pytest.mark.parametrize("operation, function, centre", [
    (iv.model_inv, lambda v: 1 / v, 2.0), (iv.model_sqrt, np.sqrt, 2.0), (iv.model_sin, np.sin, 0.7),
    (iv.model_cos, np.cos, 0.7), (iv.model_exp, np.exp, 0.3), (iv.model_log, np.log, 2.0),
    (iv.model_fabs, np.abs, 0.5), (iv.model_sq, np.square, -0.4),
])
def test_each_taylor_model_operation_against_its_function(operation, function, centre):
    layout = iv.layout(1)
    x = np.zeros((layout.rows, 1))
    x[0], x[1] = centre, 0.1
    z = operation(x)[:, 0]
    eps = np.linspace(-1, 1, 2001)
    value = function(centre + 0.1 * eps)
    gap = np.abs(value - (z[0] + z[1] * eps + z[2] * eps * eps))
    assert np.all(gap <= z[-1] + OWN_ROUNDING * (1 + np.abs(value))) and z[-1] < 1e-2
    # the first coefficients are the Taylor coefficients (central differences of the function)
    h, h2 = 1e-5, 1e-3  # steps of the first and second central differences (truncation vs rounding)
    slope = (function(centre + h) - function(centre - h)) / (2 * h)
    curvature = (function(centre + h2) - 2 * function(centre) + function(centre - h2)) / h2 ** 2
    assert z[1] == pytest.approx(0.1 * slope, rel=1e-6)
    assert z[2] == pytest.approx(0.01 * curvature / 2, rel=1e-4, abs=1e-12)


def test_a_denominator_that_may_vanish_bounds_nothing_in_a_model():
    layout = iv.layout(1)
    y = np.zeros((layout.rows, 1))
    y[0], y[1] = 0.05, 0.1
    assert np.isnan(iv.model_inv(y)).all()


def test_enclosures_of_a_real_linearisation_contain_its_values(planar2_spec):
    """The closed loop of planar2 (controller nominal, plant's masses perturbed): intervals and
    Taylor models over boxes of (q, dq, ddq, p) against casadi at random points."""
    from ctgen.codegen import linearise
    from ctgen.codegen.pipeline import GenerationOptions, symbolic_model

    model = symbolic_model(planar2_spec, GenerationOptions(symbolic_parameters=True))
    point = linearise.plant_controller_point(model)
    n, n_p = model.nq, model.p.shape[0]
    x, p = ca.SX.sym("x", 3 * n), ca.SX.sym("p", n_p)
    nominal = np.array([v for _, v in planar2_spec.parameters], float)
    A1, A2 = point(x[:n], x[n:2 * n], x[2 * n:], ca.DM([100.0] * n), ca.DM([20.0] * n), ca.DM(nominal), p)
    f = ca.Function("loop", [x, p], [ca.vertcat(ca.vec(A1), ca.vec(A2))])
    program = iv.Program.of(f)
    rng = np.random.default_rng(4)
    count, r = 20, 0.02
    centre_x = rng.uniform(-1, 1, (count, 3 * n))
    centre_p = nominal * rng.uniform(0.8, 1.2, (count, n_p))
    lo, hi = iv.enclose(program, [centre_x - r, centre_p - r], [centre_x + r, centre_p + r])
    layout = iv.layout(1)  # both inputs along one symbol: the segment centre + r eps (1, ..., 1)
    models = [np.zeros((count, k, layout.rows)) for k in (3 * n, n_p)]
    for m, c in zip(models, (centre_x, centre_p)):
        m[..., 0], m[..., 1] = c, r
    tm = iv.enclose_models(program, models)[0]
    mapped = f.map(POINTS)
    for b in range(count):
        eps = rng.uniform(-1, 1, POINTS)
        box = rng.uniform(-1, 1, (POINTS, 3 * n + n_p)) * r
        values = np.array(mapped((centre_x[b] + box[:, :3 * n]).T, (centre_p[b] + box[:, 3 * n:]).T)).T
        assert np.all(values >= lo[0][b]) and np.all(values <= hi[0][b])
        segment = np.array(mapped((centre_x[b][None] + r * eps[:, None]).T,
                                  (centre_p[b][None] + r * eps[:, None]).T)).T
        polynomial = tm[b, :, 0] + tm[b, :, 1] * eps[:, None] + tm[b, :, 2] * (eps * eps)[:, None]
        assert np.all(np.abs(segment - polynomial) <= tm[b, :, -1] + OWN_ROUNDING * (1 + np.abs(segment)))
    # the model is far tighter than the intervals along the segment (the loop's cancellations)
    assert np.median(tm[..., -1] + np.abs(tm[..., 1]) + np.abs(tm[..., 2])) < np.median(hi[0] - lo[0]) / 2


def test_an_operation_the_evaluator_lacks_is_named():
    x = ca.SX.sym("x")
    with pytest.raises(ValueError, match="OP_TAN"):
        iv.Program.of(ca.Function("f", [x], [ca.tan(x)]))
    with pytest.raises(TypeError, match="SX Function"):
        iv.Program.of(ca.Function("g", [ca.MX.sym("y")], [ca.MX.sym("y") * 0]))


def test_bad_boxes_are_refused():
    f, _ = _every_operation()
    program = iv.Program.of(f)
    with pytest.raises(ValueError, match="lower bound above"):
        iv.enclose(program, [np.ones((1, 1)), np.ones((1, 1))], [np.zeros((1, 1)), np.ones((1, 1))])
    with pytest.raises(ValueError, match="shape"):
        iv.enclose(program, [np.ones((1, 2)), np.ones((1, 1))], [np.ones((1, 2)), np.ones((1, 1))])
