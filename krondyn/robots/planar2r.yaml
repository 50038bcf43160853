# A planar two-link (2R) arm moving in a vertical plane: the textbook example of
# Spong, Hutchinson & Vidyasagar, "Robot Modeling and Control" (2006), §7.4.1,
# with uniform square-section bars of side w (centre of mass at mid-length,
# I_xx = m w^2/6, I_yy = I_zz = m (l^2 + w^2)/12 about the centre of mass).
# Units: kg, m, kg m^2. Gravity acts along -y of the base frame (the arm's plane is x-y).
name: planar2r
convention: standard
source: "Spong, Hutchinson & Vidyasagar (2006), Section 7.4.1, two-link planar arm"
gravity: [0, -g, 0]
parameters:
  g: 9.81
  l1: 1.0
  l2: 0.8
  m1: 1.0
  m2: 0.8
  w: 0.05
links:
  - joint: revolute
    a: l1
    mass: m1
    com: [-l1/2, 0, 0]
    inertia: [m1*w**2/6, m1*(l1**2 + w**2)/12, m1*(l1**2 + w**2)/12]
  - joint: revolute
    a: l2
    mass: m2
    com: [-l2/2, 0, 0]
    inertia: [m2*w**2/6, m2*(l2**2 + w**2)/12, m2*(l2**2 + w**2)/12]
