"""Generated code: the shipped pre-generated module is current with the symbolic model."""

import numpy as np
import pytest
import sympy

import ifmdh_tf
from ifmdh_tf.closed_loop import _generated_loop, loopgen
from ifmdh_tf.numeric import _generated, codegen, motor_curves, pycode
from ifmdh_tf.physics import model


@pytest.mark.parametrize("effects,maps", codegen.PREGENERATED)
def test_pregenerated_module_is_current(effects, maps):
    key = codegen._sig_key(effects, maps)
    entry = _generated.CODE[key]
    fresh = codegen.Compiled.__new__(codegen.Compiled)
    fresh.effects, fresh.maps, fresh._pre, fresh._fns = effects, maps, None, {}
    fresh.param_keys = model.specialise(effects, maps).parameter_keys
    assert tuple(entry["param_keys"]) == fresh.param_keys
    shipped = codegen.Compiled(effects, maps)
    assert shipped._pre is not None
    rng = np.random.default_rng(0)
    p = rng.uniform(0.5, 2.0, len(fresh.param_keys)).tolist()
    x = rng.uniform(0.5, 2.0, 7).tolist()
    u = [30.0, 50.0]
    for name in ("rhs", "jac_x", "jac_u", "out_jac_x", "out_jac_u"):
        if any(maps):
            continue  # the map helpers are bound per parameter set (checked in test_model)
        a = np.array(shipped.function(name)(0.3, x, u, p), float)
        b = np.array(fresh.function(name)(0.3, x, u, p), float)
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-300)
    if sympy.__version__ == _generated.SYMPY_VERSION:
        # same printer: the text must be identical (regenerate with python tools/regenerate.py)
        for name in entry["sources"]:
            assert entry["sources"][name] == fresh.source(name), f"{key}:{name} is stale"


def test_pregenerated_motor_functions_are_current():
    if sympy.__version__ == _generated.SYMPY_VERSION:
        assert _generated.MOTOR == motor_curves.numeric_sources()
    n = motor_curves._numeric()
    exprs = motor_curves._numeric_exprs()
    f = np.array([12.0, 27.74, 50.0, 63.0])
    for fw in (1.0, 0.0):  # field weakening on, off
        vals = [3, 2, 0.1, 0.3, 0.35, 0.35, 230.0, 50.0, 5.0, fw]
        for name, (args, expr) in exprs.items():
            ref = sympy.lambdify(args, expr, "numpy")
            extra = [np.array([70.0, 80.0, 150.0, 190.0])] if name == "torque" else []
            np.testing.assert_allclose(n[name](f, *extra, *vals), ref(f, *extra, *vals), rtol=1e-13)


@pytest.mark.parametrize(
    "effects", [(), ("coulomb_friction_pump", "rotor_heating", "turbulent_leakage")]
)
def test_hoisted_code_equals_the_generated_code(effects):
    # the parameter-only parts computed once (codegen.hoisted) change no value
    m = model.specialise(effects, (False, False))
    code = codegen.compiled(effects, (False, False))
    exprs = {"rhs": list(m.rhs), "jac": m.rhs.jacobian(list(m.states)).tolist()}
    fns = codegen.hoisted([m.t, list(m.states), list(m.inputs)], exprs, code.param_syms)
    (rhs, prep_rhs), (jac, prep_jac) = fns["rhs"], fns["jac"]
    rng = np.random.default_rng(5)
    for _ in range(6):
        p = rng.uniform(0.5, 2.0, len(code.param_keys)).tolist()
        x = rng.uniform(-2.0, 2.0, 7).tolist()
        u = [rng.uniform(-60.0, 60.0), rng.uniform(-200.0, 200.0)]
        t = rng.uniform(0.0, 3.0)
        np.testing.assert_allclose(rhs(t, x, u, prep_rhs(p)), code.rhs(t, x, u, p),
                                   rtol=1e-12, atol=1e-12)  # fmt: skip
        np.testing.assert_allclose(np.array(jac(t, x, u, prep_jac(p)), float),
                                   np.array(code.jac_x(t, x, u, p), float), rtol=1e-12,
                                   atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("struct", loopgen.STRUCTURES, ids=loopgen._key)
def test_pregenerated_loop_code_is_current(struct):
    for sig in loopgen.PREGENERATED:
        entry = _generated_loop.LOOP[codegen._sig_key(*sig)][loopgen._key(struct)]
        fns, states, names = loopgen._generate(sig, struct)
        assert (tuple(entry["states"]), tuple(entry["drive_params"])) == (states, names)
        shipped = loopgen.loop_code(sig, struct)
        rng = np.random.default_rng(1)
        q = rng.uniform(0.5, 2.0, len(codegen.compiled(*sig).param_keys) + len(names)).tolist()
        z = rng.uniform(0.5, 2.0, 7 + len(states)).tolist()
        w = [rng.uniform(0.0, 60.0), 50.0, 3.0]
        for name in ("rhs", "jac"):
            prep = "prep_" + name
            a = getattr(shipped, name)(0.3, z, w, getattr(shipped, prep)(q))
            b = fns[name](0.3, z, w, fns[prep](q))
            np.testing.assert_allclose(np.array(a, float), np.array(b, float), rtol=1e-13)
        if sympy.__version__ == _generated.SYMPY_VERSION:
            # regenerate with python tools/regenerate.py
            for name, src in entry["sources"].items():
                assert src == codegen.source_of(fns[name], name), f"{struct}:{name} is stale"


def _leaves(out, n):
    """A generated function's (nested) output as an array (entries, n) (constants broadcast)."""
    flat, _ = pycode.flatten(out)
    return np.array([np.broadcast_to(np.asarray(v, float), (n,)) for v in flat])


@pytest.mark.parametrize(
    "effects", [(), ("coulomb_friction_pump", "rotor_heating", "turbulent_leakage")]
)
def test_generated_functions_equal_a_plain_lambdify(effects):
    # every generated function (common subexpressions removed over nested lists, Piecewise as
    # where) against sympy's lambdify of the same expressions without either, at random
    # states on both sides of the field-weakening corner and the relief valve's crack
    from ifmdh_tf.numeric import runtime

    code = codegen.compiled(effects, (False, False))
    m = code.model
    rng = np.random.default_rng(11)
    n = 64
    p = rng.uniform(0.5, 2.0, len(code.param_keys))
    for name, (vec, build) in codegen._SPECS.items():
        args, expr = build(m, code)
        helpers = dict(runtime.NUMPY_FUNCS if vec else runtime.SCALAR_FUNCS)
        ref = sympy.lambdify(args, expr, modules=[helpers, "numpy" if vec else "math"], cse=False)
        fn = code.function(name)
        steady = name.startswith("steady")
        for k in range(n if not vec else 1):
            z = rng.uniform(-2.0, 2.0, (3 if steady else 7, n if vec else 1))
            u = np.array([rng.uniform(-6.0, 6.0, z.shape[1]), rng.uniform(-3.0, 3.0, z.shape[1])])
            if not vec:
                z, u = z[:, 0].tolist(), u[:, 0].tolist()
            call = (z, u, p.tolist()) if steady else (0.1 * k, z, u, p.tolist())
            a, b = fn(*call), ref(*call)
            width = n if vec else 1
            np.testing.assert_allclose(_leaves(a, width), _leaves(b, width), rtol=1e-12,
                                       atol=1e-12, err_msg=name)  # fmt: skip


def test_fused_steady_newton_is_the_residual_and_its_jacobian():
    code = codegen.compiled((), (False, False))
    rng = np.random.default_rng(3)
    z = rng.uniform(10.0, 100.0, (3, 20))
    z[2] *= 1e5
    u = np.array([rng.uniform(5.0, 60.0, 20), rng.uniform(0.0, 200.0, 20)])
    p = codegen.bind(ifmdh_tf.presets.paper()).p
    R, J = code.function("steady_newton")(list(z), list(u), p)
    # the same values to rounding (the fused code multiplies by 1/J_e where the other divides)
    res = code.function("steady_res")(list(z), list(u), p)
    jac = code.function("steady_jac")(list(z), list(u), p)
    np.testing.assert_allclose(_leaves(R, 20), _leaves(res, 20), rtol=1e-13)
    np.testing.assert_allclose(_leaves(J, 20), _leaves(jac, 20), rtol=1e-13)
