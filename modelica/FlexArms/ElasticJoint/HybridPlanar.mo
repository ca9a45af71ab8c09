within FlexArms.ElasticJoint;
model HybridPlanar "Two-link planar arm, rigid first joint, elastic second joint: case study of De Luca, section 5"
  parameter FlexArms.Units.Inertia JR0 = 0.01 "rotor inertia of motor 1 (direct drive)";
  parameter FlexArms.Units.Inertia JR1 = 0.002 "rotor inertia of motor 2 (mounted at joint 2)";
  parameter FlexArms.Units.Inertia JRp = 0.001 "inertia of the payload at the tip";
  parameter FlexArms.Units.Mass m1 = 1.0 "mass at joint 2 (motor 2)";
  parameter FlexArms.Units.Mass mp = 0.5 "payload mass at the tip";
  parameter FlexArms.Units.Length l1 = 0.5 "length of link 1";
  parameter FlexArms.Units.Length l2 = 0.4 "length of link 2";
  parameter FlexArms.Units.RotationalSpringConstant K = 20 "stiffness of the second joint";
  parameter Real NT(unit = "1") = 10 "transmission ratio of the second joint (NT > 1)";
  parameter FlexArms.Units.Inertia A1 = JR0 + JR1 + JRp + m1*l1^2 + mp*(l1^2 + l2^2) "constant A1";
  parameter FlexArms.Units.Inertia A2 = JRp + mp*l2^2 "constant A2";
  parameter FlexArms.Units.Inertia A3 = mp*l1*l2 "constant A3";
  parameter FlexArms.Units.Inertia A4 = (m1 + mp)*l1*l2 "constant A4 (used by the linearizing feedback)";
  parameter FlexArms.Units.Inertia A5 = (m1 + mp)*l1^2 "constant A5 (used by the linearizing feedback)";
  input FlexArms.Units.Torque tau[2] "torques of motor 1 and motor 2";
  output FlexArms.Units.Angle q[3](each start = 0, each fixed = true) "q1 link 1, q2 motor 2 (w.r.t. link 1), q3 link 2 (w.r.t. link 1)";
  output FlexArms.Units.AngularVelocity dq[3](each start = 0, each fixed = true) "time derivatives of q";
  output FlexArms.Units.Angle y[2] "outputs y = (q1, q3)";
  FlexArms.Units.Inertia B_E[3, 3] "inertia matrix B_E(q)";
  FlexArms.Units.Torque eta_E[3] "Coriolis, centrifugal and elastic terms";
equation
  B_E = [A1 + 2*A3*cos(q[3]), JR1, A2 + A3*cos(q[3]); JR1, JR1, 0; A2 + A3*cos(q[3]), 0, A2];
  eta_E = {-A3*sin(q[3])*(2*dq[1]*dq[3] + dq[3]^2), -K/NT*(q[3] - q[2]/NT), A3*sin(q[3])*dq[1]^2 + K*(q[3] - q[2]/NT)};
  der(q) = dq;
  B_E*der(dq) + eta_E = {tau[1], tau[2], 0};
  y = {q[1], q[3]};
  annotation(
    experiment(StopTime=2, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html>
<p>Section 5 of De Luca, <i>Control properties of robot arms with joint elasticity</i>: horizontal
plane, first link direct drive, second joint elastic with transmission ratio NT; masses at joint 2
(m1) and at the tip (mp). q1 = rotation of link 1, q2 = rotation of motor 2, q3 = rotation of link 2
w.r.t. link 1; U = K (q3 - q2/NT)^2 / 2; B_E(q) q'' + eta_E(q, q') = (tau1, tau2, 0) with B_E and
eta_E exactly as printed there, A1 = JR0 + JR1 + JRp + m1 l1^2 + mp (l1^2 + l2^2), A2 = JRp + mp l2^2,
A3 = mp l1 l2. The parameter values are illustrative (the paper gives none).</p>
</html>"));
end HybridPlanar;
