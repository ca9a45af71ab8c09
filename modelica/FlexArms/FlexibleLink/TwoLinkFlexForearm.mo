within FlexArms.FlexibleLink;
model TwoLinkFlexForearm "FLEXARM: rigid first link, flexible forearm with two modes (De Luca 2000; Gaz et al. 2022)"
  parameter FlexArms.Units.Length l1 = 0.3 "length of the rigid first link";
  parameter FlexArms.Units.Length l2 = 0.7 "length of the flexible forearm";
  parameter FlexArms.Units.Inertia J1 = 0.447 "J1tot: inertia of link 1 with motor and the forearm mass at the elbow";
  parameter FlexArms.Units.Inertia J2 = 0.303 "J2tot: inertia of the forearm about the elbow";
  parameter FlexArms.Units.Inertia J02 = 6.35e-4 "hub inertia of the forearm (included in J2tot; documentation)";
  parameter Real h1 = 0.336 "m.kg(1/2): coupling l1 * integral(rho phi_1) (with the tip body) of link 1 with mode 1";
  parameter Real h2 = 0.126 "m.kg(1/2): coupling l1 * integral(rho phi_2) (with the tip body) of link 1 with mode 2";
  parameter Real h3(unit = "kg.m2") = 0.195 "l1 times the first moment of the forearm about the elbow";
  parameter Real dphi0[2] = {5.74, 11.64} "phi_i'(0): hub slopes of the forearm modes, in rad/(m.kg(1/2))";
  parameter Real phiL[2] = {-1.62669, 1.09433} "phi_i(l2)/l2 (rad/(m.kg(1/2))) for the forearm tip angle (from cosim.beam.fit_deluca, signs matched to dphi0)";
  parameter FlexArms.Units.AngularVelocity omega[2] = {2*3.141592653589793*4.716, 2*3.141592653589793*14.395} "forearm eigenfrequencies (4.716, 14.395 Hz)";
  parameter Real zeta[2](each unit = "1") = {0.07, 0.03} "modal damping ratios";
  input FlexArms.Units.Torque tau[2] "motor torques at the shoulder and the elbow";
  output FlexArms.Units.Angle theta[2](each start = 0, each fixed = true) "joint angles: link 1, forearm (pinned frame) w.r.t. link 1";
  output FlexArms.Units.AngularVelocity dtheta[2](each start = 0, each fixed = true) "joint angular velocities";
  output Real delta[2](each start = 0, each fixed = true) "forearm deformation coordinates (m.kg(1/2), mass-normalised modes)";
  output Real ddelta[2](each start = 0, each fixed = true) "forearm deformation velocities (m.kg(1/2)/s)";
  output FlexArms.Units.Angle theta_joint2 "elbow motor angle theta[2] + sum phi_i'(0) delta_i";
  output FlexArms.Units.Angle y_tip "forearm tip angle w.r.t. link 1, eq. (8)";
  Real M[4, 4](unit = {{"kg.m2", "kg.m2", "", ""}, {"kg.m2", "kg.m2", "", ""}, {"", "", "1", "1"}, {"", "", "1", "1"}}) "inertia matrix of (theta1, theta2, delta1, delta2); m.kg(1/2) in the coupling blocks";
  Real c[4](unit = {"N.m", "N.m", "", ""}) "Coriolis and centrifugal terms (Christoffel symbols of M); m.kg(1/2)/s2 on the modes";
  Real H(unit = "kg.m2") "h1 delta1 + h2 delta2";
  Real dH(unit = "kg.m2/s") "h1 ddelta1 + h2 ddelta2";
equation
  H = h1*delta[1] + h2*delta[2];
  dH = h1*ddelta[1] + h2*ddelta[2];
  M = [J1 + J2 + 2*h3*cos(theta[2]) - 2*H*sin(theta[2]), J2 + h3*cos(theta[2]) - H*sin(theta[2]), h1*cos(theta[2]), h2*cos(theta[2]);
       J2 + h3*cos(theta[2]) - H*sin(theta[2]), J2, 0, 0;
       h1*cos(theta[2]), 0, 1, 0;
       h2*cos(theta[2]), 0, 0, 1];
  c = {-(2*dtheta[1]*dtheta[2] + dtheta[2]^2)*(h3*sin(theta[2]) + H*cos(theta[2])) - 2*(dtheta[1] + dtheta[2])*dH*sin(theta[2]),
       dtheta[1]^2*(h3*sin(theta[2]) + H*cos(theta[2])),
       dtheta[1]^2*h1*sin(theta[2]),
       dtheta[1]^2*h2*sin(theta[2])};
  der(theta) = dtheta;
  der(delta) = ddelta;
  M*cat(1, der(dtheta), der(ddelta)) + c + cat(1, {0, 0}, {2*zeta[1]*omega[1]*ddelta[1] + omega[1]^2*delta[1], 2*zeta[2]*omega[2]*ddelta[2] + omega[2]^2*delta[2]}) = {tau[1], tau[2], dphi0[1]*tau[2], dphi0[2]*tau[2]};
  theta_joint2 = theta[2] + dphi0*delta;
  y_tip = theta[2] + phiL*delta;
  annotation(
    experiment(StopTime=3, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html>
<p>The FLEXARM of De Luca (2000), parameters of Gaz, Cristofaro, Palumbo and De Luca (CDC 2022):
horizontal plane, q = (theta1, theta2, delta1, delta2),</p>
<pre>
  M(q) q'' + c(q, q') + (0, 0, 2 zeta_i omega_i delta_i' + omega_i^2 delta_i) = [I2; 0 phi1'(0); 0 phi2'(0)] tau
  b11 = J1 + J2 + 2 h3 c2 - 2 (h1 delta1 + h2 delta2) s2,  b12 = J2 + h3 c2 - (h1 delta1 + h2 delta2) s2
  b13 = h1 c2, b14 = h2 c2, b22 = J2, modal block identity, b23 = b24 = 0
</pre>
<p><b>Checked against the physics.</b> A forearm point at x has, with w = sum phi_i delta_i,
p = l1 (c1, s1) + x (c12, s12) + w (-s12, c12). Its kinetic energy, to first order in delta, is
J2 theta12'^2/2 + l1 c2 theta1' (S1 theta12' + sum sigma_i delta_i') - l1 s2 theta1' theta12' sum sigma_i delta_i
+ theta12' sum (int rho x phi_i) delta_i' + sum delta_i'^2/2 (S1 first moment, sigma_i = int rho phi_i, tip
body included). This gives exactly the entries above with h3 = l1 S1 and h_i = l1 sigma_i, provided
the forearm modes are its hub-and-tip modes orthonormalized and orthogonal to its rigid rotation
(the pinned frame of eqs. 11-12), which makes b23 = b24 = 0 and puts the elbow torque into the modes
through phi_i'(0) (the hub angle is theta2 + sum phi_i'(0) delta_i), while the shoulder torque does
not reach them. The published 4.716 and 14.395 Hz are indeed the forearm's hub-mode frequencies
(the one-link arm's 4.7175, 14.3949 Hz), not clamped ones. c(q, q') are the Christoffel terms of
M(q), so the undamped model conserves q'^T M q'/2 + sum omega_i^2 delta_i^2/2 (tested). Cross-check
with the fitted forearm beam (cosim.beam.fit_deluca): J0 = 0.3038 against J2tot = 0.303, |phi_i'(0)| =
5.70, 10.59 against 5.74, 11.64, l1 S1 = 0.181 against h3 = 0.195. phiL is not published; it comes
from that fit: phi_i(l)/l of its hub modes (the c_tip of cosim.beam.pinned_frame), 6 digits, signs
matched to dphi0 (tested).</p>
</html>"));
end TwoLinkFlexForearm;
