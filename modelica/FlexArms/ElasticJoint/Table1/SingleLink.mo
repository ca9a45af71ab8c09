within FlexArms.ElasticJoint.Table1;
model SingleLink "Single link with an elastic joint (Table 1, row 1), vertical plane"
  parameter FlexArms.Units.Inertia JR1 = 0.001 "rotor inertia of motor 1 (on the base)";
  parameter FlexArms.Units.Inertia IL = 0.05 "link inertia about its centre of mass";
  parameter FlexArms.Units.Mass mL = 1.0 "link mass";
  parameter FlexArms.Units.Length dL = 0.25 "joint-to-centre-of-mass distance";
  parameter FlexArms.Units.Acceleration g0 = 9.81 "gravity (vertical plane)";
  parameter FlexArms.Units.RotationalSpringConstant K1 = 100.0 "joint stiffness";
  parameter Real NT1(unit = "1") = 10.0 "transmission ratio (NT1 > 1)";
  input FlexArms.Units.Torque tau[1] "motor torques (force for a prismatic joint)";
  output FlexArms.Units.Angle q[2](each start = 0, each fixed = true) "q[1] rotor 1, q[2] link (from the horizontal)";
  output FlexArms.Units.AngularVelocity dq[2](each start = 0, each fixed = true) "time derivatives of q";
  output FlexArms.Units.Angle y[1] "link positions (the controlled outputs)";
  Real B_E[2, 2](each unit = "kg.m2") "inertia matrix B_E(q) of links and rotors";
  Real c_E[2](each unit = "N.m") "centrifugal and Coriolis terms";
  Real e_E[2](each unit = "N.m") "gravity terms";
  Real r_E[2](each unit = "N.m") "elastic terms";
equation
  B_E = [JR1, 0; 0, IL + dL^2*mL];
  c_E = {0, 0};
  e_E = {0, dL*g0*mL*cos(q[2])};
  r_E = {-K1/NT1*(q[2] - q[1]/NT1), K1*(q[2] - q[1]/NT1)};
  der(q) = dq;
  B_E*der(dq) + c_E + e_E + r_E = {tau[1], 0};
  y = {q[2]};
  annotation(
    experiment(StopTime=1, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html><p>Section-2 formulation of De Luca, <i>Control properties of robot arms with joint elasticity</i>: 2N generalized coordinates, q[2i-1] the rotor of joint i w.r.t. link i-1, q[2i] link i w.r.t. link i-1 (a rigid joint keeps its link coordinate only); U_e = sum K_i (q[2i] - q[2i-1]/NT_i)^2 / 2; kinetic energy of the links AND of the rotors, rotor i mounted on link i-1 (its angular velocity is the one of link i-1 plus its own spin), so B_E(q) q'' + c_E + e_E + r_E = tau_E, tau_E = motor torques on the rotor coordinates. B_E is the Hessian of the kinetic energy, c_E its Christoffel terms and e_E the gradient of the gravity potential (derived once with SymPy, not a project dependency) and checked in tests/test_linearization.py against an independent CasADi Euler-Lagrange derivation. Parameter values are illustrative; the structural results of Table 1 do not depend on them (generic points).</p><p>Coordinates: q[1] rotor 1, q[2] link (from the horizontal).</p></html>"));
end SingleLink;
