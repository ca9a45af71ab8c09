model MyArm "My one-link arm with an elastic joint: edit the values, add your own models beside it"
  parameter FlexArms.Units.Inertia M = 0.5 "link inertia about the joint axis";
  parameter FlexArms.Units.Inertia J = 0.25 "motor inertia, reflected through the gear";
  parameter FlexArms.Units.RotationalSpringConstant K = 120 "joint stiffness";
  parameter FlexArms.Units.Mass m = 1.2 "link mass";
  parameter FlexArms.Units.Length d = 0.3 "distance of the link centre of mass from the joint axis";
  parameter FlexArms.Units.Acceleration g0 = 9.81 "gravity acceleration";
  input FlexArms.Units.Torque tau "motor torque";
  output FlexArms.Units.Angle q(start=0, fixed=true) "link angle";
  output FlexArms.Units.Angle theta(start=0, fixed=true) "motor angle";
  output FlexArms.Units.AngularVelocity dq(start=0, fixed=true) "link angular velocity";
  output FlexArms.Units.AngularVelocity dtheta(start=0, fixed=true) "motor angular velocity";
  FlexArms.Units.Torque g "gravity torque g(q)";
equation
  g = m*g0*d*sin(q);
  der(q) = dq;
  der(theta) = dtheta;
  M*der(dq) + g + K*(q - theta) = 0;
  J*der(dtheta) + K*(theta - q) = tau;
end MyArm;
