within FlexArms.ElasticJoint.Table1;
model HybridPolar "Two-link polar arm, first joint elastic, second rigid (Table 1, row 5, note a)"
  parameter FlexArms.Units.Inertia JR1 = 0.001 "rotor inertia of motor 1 (on the base)";
  parameter FlexArms.Units.Inertia J1 = 0.1 "inertia of link 1 about the vertical axis";
  parameter FlexArms.Units.Inertia JR2p = 0.0005 "inertia of rotor 2 about the vertical axis (its spin axis is horizontal)";
  parameter FlexArms.Units.Inertia JM2 = 0.05 "inertia of motor 2 reflected through its rigid gear";
  parameter FlexArms.Units.Inertia I2 = 0.03 "transverse inertia of link 2 about its centre of mass";
  parameter FlexArms.Units.Mass m2 = 1.5 "mass of link 2";
  parameter FlexArms.Units.Length d2 = 0.3 "distance joint 2 - centre of mass of link 2";
  parameter FlexArms.Units.Acceleration g0 = 9.81 "gravity";
  parameter FlexArms.Units.RotationalSpringConstant K1 = 200.0 "stiffness of joint 1";
  parameter Real NT1(unit = "1") = 10.0 "transmission ratio of joint 1";
  input FlexArms.Units.Torque tau[2] "motor torques (force for a prismatic joint)";
  output FlexArms.Units.Angle q[3](each start = 0, each fixed = true) "q[1] rotor 1, q[2] azimuth of link 1, q[3] elevation of link 2 (rigid joint, driven by tau[2])";
  output FlexArms.Units.AngularVelocity dq[3](each start = 0, each fixed = true) "time derivatives of q";
  output FlexArms.Units.Angle y[2] "link positions (the controlled outputs)";
  Real B_E[3, 3](each unit = "kg.m2") "inertia matrix B_E(q) of links and rotors";
  Real c_E[3](each unit = "N.m") "centrifugal and Coriolis terms";
  Real e_E[3](each unit = "N.m") "gravity terms";
  Real r_E[3](each unit = "N.m") "elastic terms";
equation
  B_E = [JR1, 0, 0; 0, I2*cos(q[3])^2 + J1 + JR2p + d2^2*m2*cos(q[3])^2, 0; 0, 0, I2 + JM2 + d2^2*m2];
  c_E = {0, dq[2]*dq[3]*(-I2 - d2^2*m2)*sin(2*q[3]), dq[2]^2*(I2 + d2^2*m2)*sin(2*q[3])/2};
  e_E = {0, 0, d2*g0*m2*cos(q[3])};
  r_E = {-K1/NT1*(q[2] - q[1]/NT1), K1*(q[2] - q[1]/NT1), 0};
  der(q) = dq;
  B_E*der(dq) + c_E + e_E + r_E = {tau[1], 0, tau[2]};
  y = {q[2], q[3]};
  annotation(
    experiment(StopTime=1, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html><p>Section-2 formulation of De Luca, <i>Control properties of robot arms with joint elasticity</i>: 2N generalized coordinates, q[2i-1] the rotor of joint i w.r.t. link i-1, q[2i] link i w.r.t. link i-1 (a rigid joint keeps its link coordinate only); U_e = sum K_i (q[2i] - q[2i-1]/NT_i)^2 / 2; kinetic energy of the links AND of the rotors, rotor i mounted on link i-1 (its angular velocity is the one of link i-1 plus its own spin), so B_E(q) q'' + c_E + e_E + r_E = tau_E, tau_E = motor torques on the rotor coordinates. B_E is the Hessian of the kinetic energy, c_E its Christoffel terms and e_E the gradient of the gravity potential (derived once with SymPy, not a project dependency) and checked in tests/test_linearization.py against an independent CasADi Euler-Lagrange derivation. Parameter values are illustrative; the structural results of Table 1 do not depend on them (generic points).</p><p>Coordinates: q[1] rotor 1, q[2] azimuth of link 1, q[3] elevation of link 2 (rigid joint, driven by tau[2]).</p></html>"));
end HybridPolar;
