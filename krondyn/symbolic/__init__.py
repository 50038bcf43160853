"""The symbolic stages: transforms, kinematics (eqs 10–26), matrix calculus (Definitions 1–2), dynamics (eqs 28–55), the SymPy model view, targeted simplification and structural checks."""
