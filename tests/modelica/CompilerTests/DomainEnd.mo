within CompilerTests;
model DomainEnd "x' = -1 from x(0) = 1; the output y = sqrt(x) exists until t = 1 only"
  Real x(start = 1, fixed = true) "state, x = 1 - t";
  output Real y "sqrt(x): NaN after t = 1";
equation
  der(x) = -1;
  y = sqrt(x);
end DomainEnd;
