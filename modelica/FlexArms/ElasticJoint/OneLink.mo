within FlexArms.ElasticJoint;
model OneLink "One link with an elastic joint, reduced model (3)-(4) of De Luca (2000) with N = 1"
  parameter FlexArms.Units.Inertia M = 0.4 "link inertia about the joint axis";
  parameter FlexArms.Units.Inertia J = 0.2 "motor inertia, reflected through the gear";
  parameter FlexArms.Units.RotationalSpringConstant K = 100 "joint stiffness";
  parameter FlexArms.Units.RotationalDampingConstant D = 0 "joint damping";
  parameter FlexArms.Units.Mass m = 1.0 "link mass";
  parameter FlexArms.Units.Length d = 0.25 "distance of the link centre of mass from the joint axis";
  parameter FlexArms.Units.Acceleration g0 = 9.81 "gravity acceleration (0: horizontal plane)";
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
  M*der(dq) + g + K*(q - theta) + D*(dq - dtheta) = 0;
  J*der(dtheta) + K*(theta - q) + D*(dtheta - dq) = tau;
  annotation(
    experiment(StartTime=0, StopTime=3, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html>
<p>Eqs. (3)-(4) of De Luca (2000) for one joint, with joint damping D:</p>
<pre>
  M q'' + m g0 d sin(q) + K (q - theta) + D (q' - theta') = 0     link side   (3)
  J theta'' + K (theta - q) + D (theta' - q') = tau              motor side  (4)
</pre>
<p>q = 0 is the link hanging down, so the gravity torque is m g0 d sin(q). With S = 0 (a single
link) the reduced and the complete model coincide. Written acausally, as a user would; the
compiler solves for the derivatives.</p>
</html>"));
end OneLink;
