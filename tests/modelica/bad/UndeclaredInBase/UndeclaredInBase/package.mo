package UndeclaredInBase "a base class that uses an undeclared name"
end UndeclaredInBase;
