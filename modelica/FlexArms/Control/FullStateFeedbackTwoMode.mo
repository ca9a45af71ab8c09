within FlexArms.Control;
block FullStateFeedbackTwoMode "Full-state feedback of a one-link arm with two assumed modes: x = (q_r, q_f1, q_f2, q_r', q_f1', q_f2')"
  extends FlexArms.Control.FullStateFeedback(
    n = 6,
    Kx(unit = {"N.m/rad", "", "", "N.m.s/rad", "", ""}),
    x_d(unit = {"rad", "", "", "rad/s", "", ""}),
    x(unit = {"rad", "", "", "rad/s", "", ""}));
  annotation(
    experiment(StopTime=1, Interval=0.001),
    Documentation(info="<html>
<p>FullStateFeedback with six states, the coordinates and velocities of the 2-mode design model
(Examples.KwonBookArm2): the rigid coordinate through the end point and the two flexible
coordinates. Used with the LQ gain for Kwon and Book (1994), Fig. 10 (b) (rigid nominal
references, q_f = 0) and (c) (inverse-dynamics references). Array sizes are structural, hence
this class rather than a parameter n in the scenario.</p>
</html>"));
end FullStateFeedbackTwoMode;
