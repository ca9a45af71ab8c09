within FlexArms.FlexibleLink;
model OneLinkAssumedModes "One flexible link, general linear model M q'' + D q' + K q = B tau (Kwon and Book 1994, eq. 1)"
  parameter Integer n = 1 "number of assumed modes";
  parameter Real M[n + 1, n + 1] = identity(n + 1) "mass matrix (rigid coordinate first): kg.m2, m.kg(1/2) in the coupling row and column, 1 in the modal block";
  parameter Real D[n + 1, n + 1] = zeros(n + 1, n + 1) "damping matrix: N.m.s/rad, 1/s in the modal block";
  parameter Real K[n + 1, n + 1] = diagonal(cat(1, {0.0}, fill(100.0, n))) "stiffness matrix: N.m/rad, 1/s2 in the modal block";
  parameter Real B[n + 1] = cat(1, {1.0}, fill(1.0, n)) "input vector of the hub torque: 1, then 1/(m.kg(1/2))";
  parameter Real C_joint[n + 1] = cat(1, {1.0}, fill(1.0, n)) "joint (hub) angle = C_joint * q";
  parameter Real C_tip[n + 1] = cat(1, {1.0}, fill(0.0, n)) "tip angle seen from the joint = C_tip * q";
  parameter Real C_strain_base[n + 1] = zeros(n + 1) "bending strain at the base = C_strain_base * q";
  parameter Real C_strain_mid[n + 1] = zeros(n + 1) "bending strain at mid-span = C_strain_mid * q";
  parameter FlexArms.Units.Length l = 1.0 "link length (tip position = l * tip angle)";
  parameter FlexArms.Units.Torque Fc = 0 "Coulomb friction torque at the hub";
  parameter FlexArms.Units.RotationalDampingConstant Bv = 0 "viscous friction coefficient at the hub";
  parameter FlexArms.Units.AngularVelocity v_eps = 1e-3 "velocity scale of the smooth Coulomb model Fc tanh(w/v_eps)";
  parameter Real q_start[n + 1] = zeros(n + 1) "initial generalized coordinates (as q)";
  input FlexArms.Units.Torque tau "motor torque at the hub";
  output Real q[n + 1](start = q_start, each fixed = true) "generalized coordinates: rigid angle (rad), then modal amplitudes (m.kg(1/2), mass-normalised modes)";
  output Real dq[n + 1](each start = 0, each fixed = true) "generalized velocities (rad/s, then m.kg(1/2)/s)";
  output FlexArms.Units.Angle theta_joint "joint (hub) angle";
  output FlexArms.Units.AngularVelocity dtheta_joint "joint (hub) angular velocity";
  output FlexArms.Units.Angle y_tip "tip angle seen from the joint";
  output FlexArms.Units.Length tip_position "tip position along the arc, l * y_tip";
  output Real strain_base(unit = "1") "bending strain at the base";
  output Real strain_mid(unit = "1") "bending strain at mid-span";
  FlexArms.Units.Torque tau_f "hub friction torque";
equation
  theta_joint = C_joint*q;
  dtheta_joint = C_joint*dq;
  y_tip = C_tip*q;
  tip_position = l*y_tip;
  strain_base = C_strain_base*q;
  strain_mid = C_strain_mid*q;
  tau_f = Fc*tanh(dtheta_joint/v_eps) + Bv*dtheta_joint;
  der(q) = dq;
  M*der(dq) + D*dq + K*q = B*(tau - tau_f);
  annotation(
    experiment(StopTime=2, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html>
<p>The linear model of Kwon and Book (1994), eq. (1), with any number of assumed modes:</p>
<pre>
  M q'' + D q' + K q = B (tau - tau_f),    q = (rigid angle, delta_1 .. delta_n)
</pre>
<p>Outputs are linear maps of q: joint (hub) angle, tip angle and position, bending strain at the
base and at mid-span (strain = h/2 w'' = h/2 sum phi_i''(x) delta_i, which needs the curvature of
the mode shapes). The matrices of a given arm come from cosim.beam (modelica_parameters); the
Kwon-Book arm is FlexArms.Examples.KwonBookArm. Hub friction as in OneLinkModal.</p>
</html>"));
end OneLinkAssumedModes;
