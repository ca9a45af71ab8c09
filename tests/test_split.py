"""The cut of a large explicit model into parts compiled separately (cosim.compiler.split, chain)."""

import zipfile

import casadi as ca
import numpy as np
import pytest
from fmpy import simulate_fmu

import cosim.compiler.codegen as codegen
from cosim.compiler import build
from cosim.compiler.split import split_function


def _chained(parts, args, n_out):
    out, carry = np.full(n_out, np.nan), np.zeros(0)
    for part in parts:
        values, carry = part.fun(*args, carry)
        out[part.rows] = np.array(values).ravel()
        carry = np.array(carry).ravel()
    return out


def _example():
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    a = ca.sin(x[0]) * p[0] + ca.cos(x[1] - x[2])
    b = ca.if_else(a > 0.3, a ** 2.5, ca.fmin(a, x[2])) / (1 + p[1] ** 2)
    c = ca.atan2(b, a) + ca.exp(-x[0] * b)
    outs = [a, b, c, x[1], ca.SX(4.0), a * c - b, ca.sqrt(ca.fabs(c)) + a]  # a is used by every later part
    for k in range(30):
        outs.append(outs[-1] * 0.5 + outs[-3] - ca.tanh(outs[-2]))
    return ca.Function("f", [x, p], [ca.vertcat(*outs)])


@pytest.mark.parametrize("n_parts", [2, 3, 7])
def test_the_parts_in_a_chain_give_the_function_bit_for_bit(n_parts):
    # same process, same CasADi virtual machine, same operations on the same operands: identical doubles
    fun = _example()
    parts = split_function(fun, n_parts, ["x", "p"])
    assert len(parts) == n_parts
    assert sorted(r for p in parts for r in p.rows) == list(range(fun.nnz_out(0)))
    assert all(parts[k].n_carry_out == parts[k + 1].n_carry_in for k in range(n_parts - 1))
    rng = np.random.default_rng(3)
    for _ in range(5):
        args = [rng.normal(size=3), rng.normal(size=2)]
        ref = np.array(fun(*args)).ravel()
        assert np.array_equal(_chained(parts, args, fun.nnz_out(0)), ref, equal_nan=True)


def test_a_function_with_a_call_is_not_cut():
    # an SX function holding a call (a function that is never inlined) keeps the uncut path
    x = ca.SX.sym("x")
    inner = ca.Function("g", [x], [ca.sin(x) * 2], {"never_inline": True})
    assert split_function(ca.Function("f", [x], [ca.vertcat(inner(x) + 1, x)]), 2, ["x"]) is None
    assert split_function(ca.Function("f", [x], [ca.vertcat(ca.sin(x) * 2 + 1, x)]), 2, ["x"]) is not None


def _trace(fmu):
    res = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=0.3, step_size=1e-3, output_interval=1e-3,
                       start_values={"tau": 0.7})
    return np.column_stack([res[n] for n in res.dtype.names])


def test_a_cut_model_runs_as_the_uncut_one(tmp_path, monkeypatch):
    # OneLink is far below PART_OPS; a tiny PART_OPS cuts it into many parts
    (whole,) = build(["FlexArms.ElasticJoint.OneLink"], out_dir=tmp_path / "whole")
    monkeypatch.setattr(codegen, "PART_OPS", 5)
    (cut,) = build(["FlexArms.ElasticJoint.OneLink"], out_dir=tmp_path / "cut")
    names = zipfile.ZipFile(cut).namelist()
    assert "sources/model_ode.c" in names and "sources/model_part2.c" in names
    assert "sources/model_part0.c" not in zipfile.ZipFile(whole).namelist()
    a, b = _trace(whole), _trace(cut)
    # the same operations in the same order (exact by construction); two binaries, so the
    # comparison allows the last bits
    assert a.shape == b.shape
    span = np.ptp(a, axis=0) + 1e-300
    assert np.max(np.abs(a - b) / span) <= 1e-12
