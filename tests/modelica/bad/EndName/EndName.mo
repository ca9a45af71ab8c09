model EndName "the end clause names another class"
  Real x(start = 1, fixed = true);
equation
  der(x) = -x;
end EndNameX;
