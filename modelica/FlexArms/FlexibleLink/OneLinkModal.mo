within FlexArms.FlexibleLink;
model OneLinkModal "One flexible link, pinned frame through the centre of mass: eqs. (11)-(12) of De Luca (2000)"
  parameter Integer n = 1 "number of flexible modes";
  parameter FlexArms.Units.Inertia J0 = 1.0 "total arm inertia about the joint";
  parameter FlexArms.Units.AngularVelocity omega[n] = fill(10.0, n) "angular eigenfrequencies of the link";
  parameter Real dphi0[n] = fill(1.0, n) "phi_i'(0) of the orthonormalized modes (unit generalized mass), in rad/(m.kg(1/2))";
  parameter Real phiL[n] = fill(1.0, n) "phi_i(l)/l, for the tip angle (8), in rad/(m.kg(1/2))";
  parameter Real zeta[n](each unit = "1") = fill(0.0, n) "modal damping ratios";
  parameter FlexArms.Units.Torque Fc = 0 "Coulomb friction torque at the hub";
  parameter FlexArms.Units.RotationalDampingConstant Bv = 0 "viscous friction coefficient at the hub";
  parameter FlexArms.Units.AngularVelocity v_eps = 1e-3 "velocity scale of the smooth Coulomb model Fc tanh(w/v_eps)";
  parameter FlexArms.Units.Angle theta_start = 0 "initial angle of the pinned frame";
  parameter Real delta_start[n] = fill(0.0, n) "initial deformation coordinates (m.kg(1/2))";
  input FlexArms.Units.Torque tau "motor torque at the hub";
  output FlexArms.Units.Angle theta(start = theta_start, fixed = true) "angle of the pinned frame (axis through the centre of mass)";
  output FlexArms.Units.AngularVelocity dtheta(start = 0, fixed = true) "angular velocity of the pinned frame";
  output Real delta[n](start = delta_start, each fixed = true) "deformation coordinates (m.kg(1/2), mass-normalised modes)";
  output Real ddelta[n](each start = 0, each fixed = true) "deformation velocities (m.kg(1/2)/s)";
  output FlexArms.Units.Angle theta_joint "joint (motor) angle: theta + sum phi_i'(0) delta_i";
  output FlexArms.Units.AngularVelocity dtheta_joint "joint (motor) angular velocity";
  output FlexArms.Units.Angle y_tip "tip angle seen from the joint, eq. (8)";
  FlexArms.Units.Torque tau_f "hub friction torque";
equation
  theta_joint = theta + dphi0*delta;
  dtheta_joint = dtheta + dphi0*ddelta;
  y_tip = theta + phiL*delta;
  tau_f = Fc*tanh(dtheta_joint/v_eps) + Bv*dtheta_joint;
  der(theta) = dtheta;
  der(delta) = ddelta;
  J0*der(dtheta) = tau - tau_f;
  for i in 1:n loop
    der(ddelta[i]) + 2*zeta[i]*omega[i]*ddelta[i] + omega[i]^2*delta[i] = dphi0[i]*(tau - tau_f);
  end for;
  annotation(
    experiment(StopTime=2, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html>
<p>Eqs. (11)-(12) of De Luca (2000), with modal damping and hub friction:</p>
<pre>
  J0 theta'' = tau - tau_f
  delta_i'' + 2 zeta_i omega_i delta_i' + omega_i^2 delta_i = phi_i'(0) (tau - tau_f)
  y_tip = theta + sum phi_i(l)/l delta_i        (8)
  tau_f = Fc tanh(theta_joint'/v_eps) + Bv theta_joint'
</pre>
<p>theta is the angle of the axis through the instantaneous centre of mass (pinned frame); the
modes are the exact modes of the arm (hub, beam, tip body), orthonormalized to unit generalized
mass, so the model decouples. The joint angle measured by the motor encoder is
theta + sum phi_i'(0) delta_i. The friction acts where the motor torque acts. Its Coulomb part is
smooth (tanh, velocity scale v_eps) so that the integrators need no events; off by default. The
defaults are placeholders of one unit mode; the paper arms are in FlexArms.Examples.</p>
</html>"));
end OneLinkModal;
