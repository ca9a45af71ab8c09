within UndeclaredInBase;
partial model Base
  Real x(start = 1, fixed = true);
equation
  der(x) = -rate * x;
end Base;
