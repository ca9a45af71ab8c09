within FlexArms.ElasticJoint;
model TwoLinkPlanarFull "Two-link planar arm with elastic joints, complete model (1)-(2) of De Luca (2000), S != 0"
  extends FlexArms.ElasticJoint.PartialTwoLinkPlanar(a1 = I1 + m1*d1^2 + I2 + m2*(l1^2 + d2^2) + mm2*l1^2 + J[2]/NT2^2);
  parameter Real NT2(unit = "1") = 5 "gear ratio of motor 2 (rotor angle = NT2 * theta[2])";
  parameter FlexArms.Units.Inertia S12 = J[2]/NT2 "inertial coupling of rotor 2 with link 1, S = [0, S12; 0, 0]";
  parameter FlexArms.Units.Inertia S[2, 2] = [0, S12; 0, 0] "motor-link inertial coupling (constant, strictly upper triangular)";
equation
  M*der(dq) + S*der(dtheta) + c + g + diagonal(K)*(q - theta) + diagonal(D)*(dq - dtheta) = zeros(2);
  transpose(S)*der(dq) + diagonal(J)*der(dtheta) + diagonal(K)*(theta - q) + diagonal(D)*(dtheta - dq) = tau;
  annotation(
    experiment(StopTime=2, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html>
<p>Complete model (1)-(2) of De Luca (2000):</p>
<pre>
  M(q) q'' + S theta'' + c(q, q') + g(q) + K (q - theta) + D (q' - theta') = 0
  S^T q'' + J theta'' + K (theta - q) + D (theta' - q') = tau
</pre>
<p>Motor 2 is mounted on link 1. Its rotor, of inertia Jr2 = J[2]/NT2^2 about its axis, spins at
q1' + NT2 theta2' (theta is the motor angle reflected through the gear). Its kinetic energy
Jr2 (q1' + NT2 theta2')^2 / 2 adds Jr2 to M11, J[2] = Jr2 NT2^2 to the motor inertia, and the cross
term Jr2 NT2 q1' theta2', that is S12 = J[2]/NT2, strictly upper triangular and constant.</p>
</html>"));
end TwoLinkPlanarFull;
