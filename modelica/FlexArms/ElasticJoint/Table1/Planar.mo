within FlexArms.ElasticJoint.Table1;
model Planar "Two-link planar arm (Table 1, row 4): parallel axes, both joints elastic, rotor 2 on link 1"
  parameter FlexArms.Units.Inertia JR1 = 0.001 "rotor inertia of motor 1 (on the base)";
  parameter FlexArms.Units.Inertia JR2 = 0.0005 "rotor inertia of motor 2 (on link 1 at joint 2, axis parallel to joint 2)";
  parameter FlexArms.Units.Inertia I1 = 0.04 "inertia of link 1 about its centre of mass";
  parameter FlexArms.Units.Mass m1 = 2.0 "mass of link 1";
  parameter FlexArms.Units.Length d1 = 0.25 "distance joint 1 - centre of mass of link 1";
  parameter FlexArms.Units.Length l1 = 0.5 "length of link 1";
  parameter FlexArms.Units.Mass mr2 = 0.5 "mass of motor 2 (at joint 2)";
  parameter FlexArms.Units.Inertia I2 = 0.03 "inertia of link 2 about its centre of mass";
  parameter FlexArms.Units.Mass m2 = 1.5 "mass of link 2";
  parameter FlexArms.Units.Length d2 = 0.25 "distance joint 2 - centre of mass of link 2";
  parameter FlexArms.Units.Acceleration g0 = 9.81 "gravity along -y (vertical plane); 0 for the horizontal plane";
  parameter FlexArms.Units.RotationalSpringConstant K1 = 300.0 "stiffness of joint 1";
  parameter Real NT1(unit = "1") = 10.0 "transmission ratio of joint 1";
  parameter FlexArms.Units.RotationalSpringConstant K2 = 200.0 "stiffness of joint 2";
  parameter Real NT2(unit = "1") = 10.0 "transmission ratio of joint 2";
  input FlexArms.Units.Torque tau[2] "motor torques (force for a prismatic joint)";
  output FlexArms.Units.Angle q[4](each start = 0, each fixed = true) "q[1] rotor 1, q[2] link 1 (from the horizontal), q[3] rotor 2 (w.r.t. link 1), q[4] link 2 (w.r.t. link 1)";
  output FlexArms.Units.AngularVelocity dq[4](each start = 0, each fixed = true) "time derivatives of q";
  output FlexArms.Units.Angle y[2] "link positions (the controlled outputs)";
  Real B_E[4, 4](each unit = "kg.m2") "inertia matrix B_E(q) of links and rotors";
  Real c_E[4](each unit = "N.m") "centrifugal and Coriolis terms";
  Real e_E[4](each unit = "N.m") "gravity terms";
  Real r_E[4](each unit = "N.m") "elastic terms";
equation
  B_E = [JR1, 0, 0, 0; 0, I1 + I2 + JR2 + d1^2*m1 + l1^2*mr2 + m2*(d2^2 + 2*d2*l1*cos(q[4]) + l1^2), JR2, I2 + d2*m2*(d2 + l1*cos(q[4])); 0, JR2, JR2, 0; 0, I2 + d2*m2*(d2 + l1*cos(q[4])), 0, I2 + d2^2*m2];
  c_E = {0, d2*dq[4]*l1*m2*(-2*dq[2] - dq[4])*sin(q[4]), 0, d2*dq[2]^2*l1*m2*sin(q[4])};
  e_E = {0, g0*(d1*m1*cos(q[2]) + l1*mr2*cos(q[2]) + m2*(d2*cos(q[2] + q[4]) + l1*cos(q[2]))), 0, d2*g0*m2*cos(q[2] + q[4])};
  r_E = {-K1/NT1*(q[2] - q[1]/NT1), K1*(q[2] - q[1]/NT1), -K2/NT2*(q[4] - q[3]/NT2), K2*(q[4] - q[3]/NT2)};
  der(q) = dq;
  B_E*der(dq) + c_E + e_E + r_E = {tau[1], 0, tau[2], 0};
  y = {q[2], q[4]};
  annotation(
    experiment(StopTime=1, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html><p>Section-2 formulation of De Luca, <i>Control properties of robot arms with joint elasticity</i>: 2N generalized coordinates, q[2i-1] the rotor of joint i w.r.t. link i-1, q[2i] link i w.r.t. link i-1 (a rigid joint keeps its link coordinate only); U_e = sum K_i (q[2i] - q[2i-1]/NT_i)^2 / 2; kinetic energy of the links AND of the rotors, rotor i mounted on link i-1 (its angular velocity is the one of link i-1 plus its own spin), so B_E(q) q'' + c_E + e_E + r_E = tau_E, tau_E = motor torques on the rotor coordinates. B_E is the Hessian of the kinetic energy, c_E its Christoffel terms and e_E the gradient of the gravity potential (derived once with SymPy, not a project dependency) and checked in tests/test_linearization.py against an independent CasADi Euler-Lagrange derivation. Parameter values are illustrative; the structural results of Table 1 do not depend on them (generic points).</p><p>Coordinates: q[1] rotor 1, q[2] link 1 (from the horizontal), q[3] rotor 2 (w.r.t. link 1), q[4] link 2 (w.r.t. link 1).</p></html>"));
end Planar;
