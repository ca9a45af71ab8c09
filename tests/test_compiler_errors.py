"""Bad input: each case gives its exact message and leaves nothing in the output folder."""

from pathlib import Path

import pytest

from cosim.cli import main
from cosim.compiler import build
from cosim.compiler import package as package_module
from cosim.errors import (BuildError, HigherIndexError, ModelicaSyntaxError, SingularModelError,
                          UnbalancedModelError, UndeclaredNameError, UnknownClassError,
                          UnknownFunctionError, UnsupportedConstructError)

BAD = Path(__file__).resolve().parent / "modelica" / "bad"

CASES = {
    "SyntaxError": (ModelicaSyntaxError,
                    f"{BAD}/SyntaxError/SyntaxError.mo:5:1: syntax error: missing ';' at 'end'"),
    "Unbalanced": (UnbalancedModelError,
                   "Unbalanced: unbalanced model: 1 equation(s) for 2 unknown(s) (too few equations); "
                   "unknowns: der(x), y"),
    "StructurallySingular": (SingularModelError,
                             "StructurallySingular: structurally singular model: no unknown left for "
                             "equation 3: (y-(2*x)) = 0; unknowns no equation determines: z"),
    "Singular": (SingularModelError,
                 "Singular: singular model: equations 1, 2 cannot be solved for der(x), der(y) "
                 "(their Jacobian is rank deficient at generic points)"),
    # an entry that cancels to rounding noise (2e-16) is no equation for b, however scaled
    "Cancelling": (SingularModelError,
                   "Cancelling: singular model: equations 3 cannot be solved for b "
                   "(their Jacobian is rank deficient at generic points)"),
    "HigherIndex": (HigherIndexError,
                    "HigherIndex: higher-index model: equation 3: ((x1+x2)-1) = 0 involves no derivative "
                    "or algebraic unknown (it constrains states, inputs or parameters only); index "
                    "reduction is not supported"),
    "UndeclaredName": (UndeclaredNameError,
                       f"{BAD}/UndeclaredName/UndeclaredName.mo:7:18: undeclared variable 'qq' in "
                       "UndeclaredName; close names: q, dq"),
    "UnknownFunction": (UnknownFunctionError,
                        f"{BAD}/UnknownFunction/UnknownFunction.mo:4:12: unknown function 'sine' in "
                        "UnknownFunction; close names: sin, sinh, sign, asin, min"),
    "EndName": (ModelicaSyntaxError,
                f"{BAD}/EndName/EndName.mo:5:5: syntax error: 'end EndNameX;' closes class 'EndName' "
                "(opened at line 1)"),
    "Unsupported": (UnsupportedConstructError,
                    "Unsupported: unsupported construct: when-equation (events are not supported)"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_model_gives_exact_message_and_no_file(name, tmp_path):
    error, message = CASES[name]
    out = tmp_path / "fmus"
    with pytest.raises(error) as info:
        build([name], out_dir=out, roots=[BAD / name])
    assert str(info.value) == message
    assert not out.exists() or list(out.iterdir()) == []


def test_undeclared_name_in_a_base_class_points_to_the_base(tmp_path):
    with pytest.raises(UndeclaredNameError) as info:
        build(["UndeclaredInBase.Child"], out_dir=tmp_path, roots=[BAD / "UndeclaredInBase"])
    assert str(info.value) == (f"{BAD}/UndeclaredInBase/UndeclaredInBase/Base.mo:5:13: undeclared "
                               "variable 'rate' in UndeclaredInBase.Child; close names: ratee")


def test_end_names_are_checked_through_comments_strings_and_short_classes(tmp_path):
    from cosim.compiler.diagnostics import file_classes

    text = """within P;
package Q "end X; in a string"
  type Angle = Real(unit = "rad");  // end Y; in a comment
  model M
    Real x;
  equation
    if x > 0 then x = 1; else x = 2; end if;
  end M;
  /* end Z; */
end Q;
"""
    assert file_classes(tmp_path / "Q.mo", text) == ["P.Q", "P.Q.M"]
    operators = """package R
  operator record C
    Real re;
    operator '+'
      function add
        input C a; input C b; output C c;
      algorithm
        c := C(a.re + b.re);
      end add;
    end '+';
  end C;
  operator plus
  end plus;
  model M
    Real y = apply(function h(k = 2), 1.0);
  end M;
end R;
"""
    assert file_classes(tmp_path / "R.mo", operators) == ["R", "R.C", "R.C.add", "R.plus", "R.M"]
    with pytest.raises(ModelicaSyntaxError, match=r"Q.mo:3:7: syntax error: 'end N;' closes class 'M'"):
        file_classes(tmp_path / "Q.mo", "package Q\n  model M\n  end N;\nend Q;\n")


def test_undeclared_name_is_looked_for_in_its_own_class(tmp_path):
    # model A declares 'gain', model M of the same file uses it undeclared: the error points at M
    (tmp_path / "P").mkdir()
    (tmp_path / "P" / "package.mo").write_text("""package P
  model A
    parameter Real gain = 2;
    Real x(start = 1, fixed = true);
  equation
    der(x) = -gain * x;
  end A;
  model M
    Real x(start = 1, fixed = true);
  equation
    der(x) = -gain * x;
  end M;
end P;
""")
    with pytest.raises(UndeclaredNameError) as info:
        build(["P.M"], out_dir=tmp_path / "out", roots=[tmp_path / "P"])
    assert str(info.value).startswith(f"{tmp_path}/P/package.mo:11:15: undeclared variable 'gain' in P.M")


def test_unknown_class_lists_close_names(tmp_path):
    with pytest.raises(UnknownClassError) as info:
        build(["FlexArms.ElasticJoint.OneLnk"], out_dir=tmp_path)
    assert str(info.value).startswith(
        "unknown class 'FlexArms.ElasticJoint.OneLnk'; close names: FlexArms.ElasticJoint.OneLink")
    assert list(tmp_path.iterdir()) == []


def test_cli_reports_error_and_exit_code(tmp_path, capsys):
    code = main(["build", "FlexArms.NoSuchArm", "--out", str(tmp_path / "fmus")])
    assert code == 1
    assert "cosim build: error: unknown class 'FlexArms.NoSuchArm'" in capsys.readouterr().err
    assert not (tmp_path / "fmus").exists()


def test_failed_gcc_leaves_no_partial_fmu(tmp_path, monkeypatch):
    out = tmp_path / "fmus"
    out.mkdir()
    (out / "FlexArms_ElasticJoint_OneLink.fmu").write_bytes(b"previous build")
    monkeypatch.setattr(package_module, "CFLAGS", package_module.CFLAGS + ["-include", "/nonexistent/broken.h"])
    with pytest.raises(BuildError, match="gcc failed"):
        build(["FlexArms.ElasticJoint.OneLink"], out_dir=out)
    # the earlier archive is untouched and no temporary file is left beside it
    assert [p.name for p in out.iterdir()] == ["FlexArms_ElasticJoint_OneLink.fmu"]
    assert (out / "FlexArms_ElasticJoint_OneLink.fmu").read_bytes() == b"previous build"
