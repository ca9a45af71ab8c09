model UndeclaredName "qq is used but never declared"
  parameter Real K = 100;
  Real q(start = 0, fixed = true);
  Real dq(start = 0, fixed = true);
equation
  der(q) = dq;
  der(dq) = -K * qq; // q was meant
end UndeclaredName;
