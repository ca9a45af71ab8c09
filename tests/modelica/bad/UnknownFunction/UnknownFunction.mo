model UnknownFunction "sin misspelt"
  Real x(start = 0, fixed = true);
equation
  der(x) = sine(time);
end UnknownFunction;
