within CompilerTests;
model MixedBlocks "A nonlinear block feeding a 3x3 linear block that feeds another nonlinear block"
  input Real u "input";
  output Real x[2](start = {1, 0}) "states";
  Real y1 "first unknown of the first nonlinear block";
  Real y2 "second unknown of the first nonlinear block";
  Real v[3] "unknowns of the linear block (matrix depends on y1, y2)";
  Real r "unknown of the second nonlinear block (depends on v)";
equation
  y1 + y2^3/3 = x[1];
  y2 - 0.3*sin(y1) = x[2];
  (2 + cos(y1))*v[1] + v[2] + 0.5*v[3] = 1 + u;
  v[1] + (3 + sin(y2))*v[2] + v[3] = x[1];
  0.5*v[1] + v[2] + (4 + y1^2)*v[3] = x[2];
  r + r^3 = v[1] + v[3];
  der(x[1]) = -y1 + u + v[2];
  der(x[2]) = -2*y2 + x[1] - r;
end MixedBlocks;
