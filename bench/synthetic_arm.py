"""A synthetic arm-like Modelica model of any size, written by the bench (and the tests) itself.

n link coordinates q with a dense mass matrix M_ij(q) = a_ij cos(q_i - q_j), the matching
Coriolis-like terms c_i = sum_j a_ij sin(q_i - q_j) dq_j^2 (those of an n-link planar chain with
point masses), n elastic joints with stiffness K and damping D, and n motors of inertia J:

    M(q) q'' + c(q, q') + K (q - theta) + D q' = 0
    J theta'' + K (theta - q) = tau

a is symmetric positive definite (diagonally dominant), so M(q) = a o C(q) with C_ij = cos(q_i - q_j)
positive semidefinite and unit-diagonal is positive definite for every q (Schur product theorem).
The link-side mass matrix is one dense linear block of n unknowns der(dq).
"""

from pathlib import Path

__all__ = ["synthetic_arm_source", "write_synthetic_arm", "class_name"]

PACKAGE = "SyntheticArms"


def class_name(n):
    """Full Modelica class name of the n-link model."""
    return f"{PACKAGE}.Arm{n}"


def _matrix(rows):
    return "[" + "; ".join(", ".join(f"{v:.6g}" for v in row) for row in rows) + "]"


def _vector(values):
    return "{" + ", ".join(f"{v:.6g}" for v in values) + "}"


def _coefficients(n):
    """a_ij: diagonally dominant, symmetric, smooth in i and j (deterministic, no random numbers)."""
    a = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(n):
            a[i][j] = 0.3 / (1 + abs(i - j)) if i != j else 0.5 + 0.3 * (n - i) + 0.1 * n
    return a


def synthetic_arm_source(n):
    """Modelica source (one class, ``within SyntheticArms;``) of the n-link model."""
    a = _coefficients(n)
    q0 = [0.3 * (-1) ** i + 0.05 * i for i in range(n)]
    th0 = [v + 0.1 for v in q0]
    lines = [
        f"within {PACKAGE};",
        f'model Arm{n} "Synthetic {n}-link arm with elastic joints: dense mass matrix a_ij cos(q_i - q_j)"',
        f'  parameter Real a[{n}, {n}] = {_matrix(a)} "inertia coefficients";',
        f'  parameter Real K[{n}] = {_vector([400.0 + 50 * i for i in range(n)])} "joint stiffnesses";',
        f'  parameter Real D[{n}] = {_vector([0.5] * n)} "joint dampings";',
        f'  parameter Real J[{n}] = {_vector([0.2 + 0.02 * i for i in range(n)])} "motor inertias";',
        f'  input Real tau[{n}](each start = 0) "motor torques";',
        f'  output Real q[{n}](start = {_vector(q0)}, each fixed = true) "link coordinates";',
        f'  output Real theta[{n}](start = {_vector(th0)}, each fixed = true) "motor angles";',
        f'  output Real dq[{n}](each start = 0, each fixed = true) "link velocities";',
        f'  output Real dtheta[{n}](each start = 0, each fixed = true) "motor velocities";',
        f'  Real M[{n}, {n}] "mass matrix";',
        f'  Real c[{n}] "Coriolis-like torques";',
        "equation",
    ]
    for i in range(1, n + 1):
        for j in range(1, n + 1):
            lines.append(f"  M[{i}, {j}] = a[{i}, {j}]*cos(q[{i}] - q[{j}]);")
        terms = " + ".join(f"a[{i}, {j}]*sin(q[{i}] - q[{j}])*dq[{j}]^2" for j in range(1, n + 1) if j != i)
        lines.append(f"  c[{i}] = {terms or '0'};")
    lines += [
        "  der(q) = dq;",
        "  der(theta) = dtheta;",
        "  M*der(dq) + c + diagonal(K)*(q - theta) + diagonal(D)*dq = zeros(" + str(n) + ");",
        "  diagonal(J)*der(dtheta) + diagonal(K)*(theta - q) = tau;",
        f"end Arm{n};",
    ]
    return "\n".join(lines) + "\n"


def write_synthetic_arm(root, n):
    """Write the package ``SyntheticArms`` holding only ``Arm<n>`` under ``root/n<n>``; return its folder.

    One package per size, so that building one size parses only its own source.
    """
    folder = Path(root) / f"n{n}" / PACKAGE
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "package.mo").write_text(f'package {PACKAGE} "synthetic arms for the scaling bench"\nend {PACKAGE};\n')
    (folder / "package.order").write_text(f"Arm{n}\n")
    (folder / f"Arm{n}.mo").write_text(synthetic_arm_source(n))
    return folder
