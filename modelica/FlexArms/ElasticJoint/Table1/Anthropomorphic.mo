within FlexArms.ElasticJoint.Table1;
model Anthropomorphic "Three-link anthropomorphic arm (Table 1, row 7): azimuth, shoulder, elbow, all elastic"
  parameter FlexArms.Units.Inertia JR1 = 0.001 "rotor inertia of motor 1 (on the base)";
  parameter FlexArms.Units.Inertia J1 = 0.1 "inertia of link 1 about the vertical axis";
  parameter FlexArms.Units.Inertia JR2p = 0.0005 "inertia of rotor 2 about the vertical axis (its spin axis is horizontal)";
  parameter FlexArms.Units.Inertia JR2 = 0.0005 "rotor inertia of motor 2 (on link 1)";
  parameter FlexArms.Units.Inertia JR3p = 0.0003 "inertia of rotor 3 about the vertical axis";
  parameter FlexArms.Units.Inertia JR3 = 0.0003 "rotor inertia of motor 3 (on link 2 at the elbow, axis parallel to joint 3)";
  parameter FlexArms.Units.Inertia I2 = 0.04 "transverse inertia of link 2 about its centre of mass";
  parameter FlexArms.Units.Mass m2 = 2.0 "mass of link 2";
  parameter FlexArms.Units.Length d2 = 0.25 "distance joint 2 - centre of mass of link 2";
  parameter FlexArms.Units.Length l2 = 0.5 "length of link 2";
  parameter FlexArms.Units.Mass mr3 = 0.5 "mass of motor 3 (at the elbow)";
  parameter FlexArms.Units.Inertia I3 = 0.03 "transverse inertia of link 3 about its centre of mass";
  parameter FlexArms.Units.Mass m3 = 1.5 "mass of link 3";
  parameter FlexArms.Units.Length d3 = 0.25 "distance joint 3 - centre of mass of link 3";
  parameter FlexArms.Units.Acceleration g0 = 9.81 "gravity";
  parameter FlexArms.Units.RotationalSpringConstant K1 = 300.0 "stiffness of joint 1";
  parameter Real NT1(unit = "1") = 10.0 "transmission ratio of joint 1";
  parameter FlexArms.Units.RotationalSpringConstant K2 = 300.0 "stiffness of joint 2";
  parameter Real NT2(unit = "1") = 10.0 "transmission ratio of joint 2";
  parameter FlexArms.Units.RotationalSpringConstant K3 = 200.0 "stiffness of joint 3";
  parameter Real NT3(unit = "1") = 10.0 "transmission ratio of joint 3";
  input FlexArms.Units.Torque tau[3] "motor torques (force for a prismatic joint)";
  output FlexArms.Units.Angle q[6](each start = 0, each fixed = true) "q[1] rotor 1, q[2] azimuth of link 1, q[3] rotor 2 (on link 1), q[4] elevation of link 2, q[5] rotor 3 (on link 2), q[6] link 3 w.r.t. link 2";
  output FlexArms.Units.AngularVelocity dq[6](each start = 0, each fixed = true) "time derivatives of q";
  output FlexArms.Units.Angle y[3] "link positions (the controlled outputs)";
  Real B_E[6, 6](each unit = "kg.m2") "inertia matrix B_E(q) of links and rotors";
  Real c_E[6](each unit = "N.m") "centrifugal and Coriolis terms";
  Real e_E[6](each unit = "N.m") "gravity terms";
  Real r_E[6](each unit = "N.m") "elastic terms";
equation
  B_E = [JR1, 0, 0, 0, 0, 0; 0, I2*cos(q[4])^2 + I3*cos(q[4] + q[6])^2 + J1 + JR2p + JR3p + d2^2*m2*cos(q[4])^2 + l2^2*mr3*cos(q[4])^2 + m3*(d3*cos(q[4] + q[6]) + l2*cos(q[4]))^2, 0, 0, 0, 0; 0, 0, JR2, 0, 0, 0; 0, 0, 0, I2 + I3 + JR3 + d2^2*m2 + l2^2*mr3 + m3*(d3^2 + 2*d3*l2*cos(q[6]) + l2^2), JR3, I3 + d3*m3*(d3 + l2*cos(q[6])); 0, 0, 0, JR3, JR3, 0; 0, 0, 0, I3 + d3*m3*(d3 + l2*cos(q[6])), 0, I3 + d3^2*m3];
  c_E = {0, -2*dq[2]*(I2*dq[4]*sin(2*q[4])/2 + I3*dq[4]*sin(2*q[4] + 2*q[6])/2 + I3*dq[6]*sin(2*q[4] + 2*q[6])/2 + d2^2*dq[4]*m2*sin(2*q[4])/2 + d3^2*dq[4]*m3*sin(2*q[4] + 2*q[6])/2 + d3^2*dq[6]*m3*sin(2*q[4] + 2*q[6])/2 + d3*dq[4]*l2*m3*sin(2*q[4] + q[6]) + d3*dq[6]*l2*m3*sin(q[6])/2 + d3*dq[6]*l2*m3*sin(2*q[4] + q[6])/2 + dq[4]*l2^2*m3*sin(2*q[4])/2 + dq[4]*l2^2*mr3*sin(2*q[4])/2), 0, I2*dq[2]^2*sin(2*q[4])/2 + I3*dq[2]^2*sin(2*q[4] + 2*q[6])/2 + d2^2*dq[2]^2*m2*sin(2*q[4])/2 + d3^2*dq[2]^2*m3*sin(2*q[4] + 2*q[6])/2 + d3*dq[2]^2*l2*m3*sin(2*q[4] + q[6]) - 2*d3*dq[4]*dq[6]*l2*m3*sin(q[6]) - d3*dq[6]^2*l2*m3*sin(q[6]) + dq[2]^2*l2^2*m3*sin(2*q[4])/2 + dq[2]^2*l2^2*mr3*sin(2*q[4])/2, 0, I3*dq[2]^2*sin(2*q[4] + 2*q[6])/2 + d3^2*dq[2]^2*m3*sin(2*q[4] + 2*q[6])/2 + d3*dq[2]^2*l2*m3*sin(q[4] + q[6])*cos(q[4]) + d3*dq[4]^2*l2*m3*sin(q[6])};
  e_E = {0, 0, 0, g0*(d2*m2*cos(q[4]) + l2*mr3*cos(q[4]) + m3*(d3*cos(q[4] + q[6]) + l2*cos(q[4]))), 0, d3*g0*m3*cos(q[4] + q[6])};
  r_E = {-K1/NT1*(q[2] - q[1]/NT1), K1*(q[2] - q[1]/NT1), -K2/NT2*(q[4] - q[3]/NT2), K2*(q[4] - q[3]/NT2), -K3/NT3*(q[6] - q[5]/NT3), K3*(q[6] - q[5]/NT3)};
  der(q) = dq;
  B_E*der(dq) + c_E + e_E + r_E = {tau[1], 0, tau[2], 0, tau[3], 0};
  y = {q[2], q[4], q[6]};
  annotation(
    experiment(StopTime=1, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html><p>Section-2 formulation of De Luca, <i>Control properties of robot arms with joint elasticity</i>: 2N generalized coordinates, q[2i-1] the rotor of joint i w.r.t. link i-1, q[2i] link i w.r.t. link i-1 (a rigid joint keeps its link coordinate only); U_e = sum K_i (q[2i] - q[2i-1]/NT_i)^2 / 2; kinetic energy of the links AND of the rotors, rotor i mounted on link i-1 (its angular velocity is the one of link i-1 plus its own spin), so B_E(q) q'' + c_E + e_E + r_E = tau_E, tau_E = motor torques on the rotor coordinates. B_E is the Hessian of the kinetic energy, c_E its Christoffel terms and e_E the gradient of the gravity potential (derived once with SymPy, not a project dependency) and checked in tests/test_linearization.py against an independent CasADi Euler-Lagrange derivation. Parameter values are illustrative; the structural results of Table 1 do not depend on them (generic points).</p><p>Coordinates: q[1] rotor 1, q[2] azimuth of link 1, q[3] rotor 2 (on link 1), q[4] elevation of link 2, q[5] rotor 3 (on link 2), q[6] link 3 w.r.t. link 2.</p></html>"));
end Anthropomorphic;
