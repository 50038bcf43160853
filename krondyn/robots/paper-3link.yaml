# The three-link manipulator of Le, Nguyen & Nguyen (2020), "Dynamic model with
# a new formulation of Coriolis/centrifugal matrix for robot manipulators",
# J. Computer Science and Cybernetics 36(1), Section 5: Figure 2, Table 1 (DH),
# eq. (60) (centroids) and eq. (71) (numbers); the arm is from Murray, Li &
# Sastry (1994), p. 172. Units: kg, m, kg m^2. g = 9.807 m/s^2 as in eq. (18).
# Table 1 prints no alpha_2; the frames of Figure 2 and eq. (56) give alpha_2 = 0.
name: paper-3link
convention: standard
source: "Le, Nguyen & Nguyen (2020), Section 5, Table 1 and eq. (71)"
gravity: [0, 0, -g]
parameters:
  g: 9.807
  l0: 0.294
  r0: 0.140
  m1: 5.248
  I1xx: 83.5e-3
  I1yy: 30.4e-3
  I1zz: 83.5e-3
  l1: 0.190
  r1: 0.088
  m2: 2.412
  I2xx: 15.9e-3
  I2yy: 40.5e-3
  I2zz: 40.5e-3
  l2: 0.170
  r2: 0.080
  m3: 1.577
  I3xx: 7.9e-3
  I3yy: 20.2e-3
  I3zz: 20.2e-3
links:
  - joint: revolute
    d: l0
    alpha: -pi/2
    mass: m1
    com: [0, l0 - r0, 0]
    inertia: [I1xx, I1yy, I1zz]
  - joint: revolute
    a: l1
    mass: m2
    com: [r1 - l1, 0, 0]
    inertia: [I2xx, I2yy, I2zz]
  - joint: revolute
    a: l2
    mass: m3
    com: [r2 - l2, 0, 0]
    inertia: [I3xx, I3yy, I3zz]
