within ShapingTests;
model OneMode "One mode driven through its spring by a command: x'' + 2 zeta omega x' + omega^2 x = omega^2 u"
  parameter Real omega = 6.283185307179586 "natural frequency (rad/s)";
  parameter Real zeta = 0 "damping ratio";
  input Real u "command (the rest position of the mode)";
  output Real x(start = 0, fixed = true) "position";
  output Real dx(start = 0, fixed = true) "velocity";
  output Real d "deformation x - u";
equation
  der(x) = dx;
  der(dx) = omega^2*(u - x) - 2*zeta*omega*dx;
  d = x - u;
  annotation(
    experiment(StopTime=3, Interval=0.001, Tolerance=1e-10),
    Documentation(info="<html><p>The single mode of the input-shaping checks: a unit step of u leaves
x - u oscillating with amplitude 1 (undamped); a shaped step leaves the shaper's residual
vibration V. A negative zeta makes it diverge (the failing run of the sweep tests).</p></html>"));
end OneMode;
