within FlexArms.ElasticJoint;
partial model PartialTwoLinkPlanar "Declarations, kinematics and the rigid-arm terms M(q), c(q, dq), g(q) of the two-link planar arm"
  parameter FlexArms.Units.Length l1 = 0.5 "length of link 1";
  parameter FlexArms.Units.Length d1 = 0.25 "distance from joint 1 to the centre of mass of link 1";
  parameter FlexArms.Units.Length d2 = 0.25 "distance from joint 2 to the centre of mass of link 2";
  parameter FlexArms.Units.Mass m1 = 2.0 "mass of link 1";
  parameter FlexArms.Units.Mass m2 = 1.5 "mass of link 2";
  parameter FlexArms.Units.Mass mm2 = 0.5 "mass of motor 2, located at joint 2 on link 1";
  parameter FlexArms.Units.Inertia I1 = 0.0417 "inertia of link 1 about its centre of mass";
  parameter FlexArms.Units.Inertia I2 = 0.0313 "inertia of link 2 about its centre of mass";
  parameter FlexArms.Units.Inertia J[2] = {0.5, 0.2} "motor inertias, reflected through the gears";
  parameter FlexArms.Units.RotationalSpringConstant K[2] = {800, 400} "joint stiffnesses";
  parameter FlexArms.Units.RotationalDampingConstant D[2] = {0, 0} "joint dampings";
  parameter FlexArms.Units.Acceleration g0 = 9.81 "gravity along -y (vertical plane); 0 for the horizontal plane";
  parameter FlexArms.Units.Angle q_start[2] = {0, 0} "initial link angles (the arm starts at rest in static equilibrium)";
  parameter FlexArms.Units.Inertia a1 = I1 + m1*d1^2 + I2 + m2*(l1^2 + d2^2) + mm2*l1^2 "inertia constant";
  parameter FlexArms.Units.Inertia a2 = m2*l1*d2 "inertia constant";
  parameter FlexArms.Units.Inertia a3 = I2 + m2*d2^2 "inertia constant";
  parameter FlexArms.Units.Angle theta_start[2] = {q_start[1] + g0*((m1*d1 + (m2 + mm2)*l1)*cos(q_start[1]) + m2*d2*cos(q_start[1] + q_start[2]))/K[1], q_start[2] + g0*m2*d2*cos(q_start[1] + q_start[2])/K[2]} "motor angles of the static equilibrium at q_start";
  input FlexArms.Units.Torque tau[2] "motor torques";
  output FlexArms.Units.Angle q[2](start = q_start, each fixed = true) "link angles (q[1] from the horizontal, q[2] relative to link 1)";
  output FlexArms.Units.Angle theta[2](start = theta_start, each fixed = true) "motor angles";
  output FlexArms.Units.AngularVelocity dq[2](each start = 0, each fixed = true) "link angular velocities";
  output FlexArms.Units.AngularVelocity dtheta[2](each start = 0, each fixed = true) "motor angular velocities";
  FlexArms.Units.Inertia M[2, 2] "link inertia matrix M(q)";
  FlexArms.Units.Torque c[2] "Coriolis and centrifugal torques c(q, dq)";
  FlexArms.Units.Torque g[2] "gravity torques g(q)";
equation
  M = [a1 + 2*a2*cos(q[2]), a3 + a2*cos(q[2]); a3 + a2*cos(q[2]), a3];
  c = {-a2*sin(q[2])*(2*dq[1]*dq[2] + dq[2]^2), a2*sin(q[2])*dq[1]^2};
  g = {g0*((m1*d1 + (m2 + mm2)*l1)*cos(q[1]) + m2*d2*cos(q[1] + q[2])), g0*m2*d2*cos(q[1] + q[2])};
  der(q) = dq;
  der(theta) = dtheta;
  annotation(Documentation(info="<html><p>Shared by TwoLinkPlanar (reduced model, S = 0) and
TwoLinkPlanarFull (complete model): parameters, states, M(q), c(q, q'), g(q) and the kinematic
equations. Each concrete model adds its two dynamic equations.</p></html>"));
end PartialTwoLinkPlanar;
