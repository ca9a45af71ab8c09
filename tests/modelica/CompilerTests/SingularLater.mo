within CompilerTests;
model SingularLater "A 2x2 linear block whose matrix becomes singular at t = 0.5"
  output Real x(start = 0.2) "state";
  Real y[2] "unknowns of the linear block: y = {1 - x, x} while it is regular";
  Real s "0.5 - t until t = 0.5, then 0";
equation
  s = if time < 0.5 then 0.5 - time else 0;
  y[1] + y[2] = 1;
  y[1] + (1 + s)*y[2] = 1 + s*x;
  der(x) = y[1] - 2*x;
  annotation(Documentation(info="<html><p>Matrix [1, 1; 1, 1 + s]: regular while s &gt; 0, exactly
singular from t = 0.5 on. Built with the block solved numerically, the FMU must refuse to go on
and name the block.</p></html>"));
end SingularLater;
