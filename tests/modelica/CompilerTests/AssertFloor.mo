within CompilerTests;
model AssertFloor "x' = -1 from x(0) = 1 with assert(x > 0.5): valid until t = 0.5"
  Real x(start = 1, fixed = true) "state, x = 1 - t";
  output Real y "2 x";
equation
  der(x) = -1;
  y = 2*x;
  assert(x > 0.5, "x fell to 0.5: the model is valid for x > 0.5 only");
end AssertFloor;
