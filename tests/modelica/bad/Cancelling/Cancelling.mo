model Cancelling "the third equation does not depend on b: its Jacobian entry cancels to rounding noise"
  parameter Real p = 1.3;
  Real x(start = 1.0, fixed = true);
  Real a;
  Real b;
equation
  der(x) = -a;
  a + b = x;
  (b + p)^2 - b^2 - 2*p*b - p^2 + 0*a = x - x;
end Cancelling;
