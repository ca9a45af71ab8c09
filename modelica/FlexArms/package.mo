within ;
package FlexArms "Robots with elastic joints and flexible links, for FMI co-simulation"
  annotation(version = "0.1.0", Documentation(info="<html>
<p>Models of the papers in <code>shared/papers</code>: De Luca (2000), <i>Feedforward/feedback laws
for the control of flexible robots</i>; De Luca, <i>Control properties of robot arms with joint
elasticity</i>; Kwon and Book (1994), <i>A time-domain inverse dynamic tracking control of a
single-link flexible manipulator</i>.</p>
<p>Every class compiles to an FMI 2.0 FMU (Model Exchange and Co-Simulation) with
<code>cosim build</code>, through the embedded pymoca + CasADi compiler or OpenModelica.
The sources use no Modelica Standard Library class, so both compilers read them as they are.
Every state has <code>fixed = true</code> on its start value (the initial condition), every
physical quantity a unit (<code>&quot;1&quot;</code> where dimensionless).</p>
</html>"));
end FlexArms;
