within UndeclaredInBase;
model Child "declares ratee, not rate"
  extends Base;
  parameter Real ratee = 2;
end Child;
