# The Stanford (Scheinman) arm, standard DH, joint 3 prismatic.
#
# Numbers: exactly those of the Robotics Toolbox for Python, roboticstoolbox
# 1.5.0, roboticstoolbox/models/DH/Stanford.py, class Stanford, which cites:
#   - kinematics: R. Paul, "Modelling, trajectory calculation and servoing of a
#     computer controlled arm", Stanford AI Memo AIM-177, 1972, Figure 2.3;
#   - dynamics: R. P. Paul, "Robot Manipulators: Mathematics, Programming and
#     Control", MIT Press, 1981, Tables 6.5 and 6.6;
#   - Dobrotin & Scheinman, "Design of a computer controlled manipulator for
#     robot research", IJCAI 1973 (joint ranges).
#
# Units: SI -- m, rad, kg, kg m^2. Joint 3 is prismatic (q3 in m, added to d3);
# its toolbox range is 12 in to 50 in (0.3048 m to 1.27 m).
#
# Notes:
# * The toolbox knows no gear ratios, only the reflected armature inertias, so
#   it sets G = 1 and Jm = the armature inertia at the joint (kg m^2; for the
#   prismatic joint 3 an effective mass in kg). They enter M's diagonal as
#   G^2 Jm = Jm and dominate it (e.g. 2.193 at joint 2). No friction (B = 0,
#   Tc = 0 in the toolbox). Drop the actuator blocks for the rigid arm alone.
# * Products of inertia are zero in the toolbox: [xx, yy, zz] about the centre
#   of mass, axes parallel to link frame i.
# * Link 5's tensor diag(0.003, 0.0004, 0) is only positive semi-definite and
#   breaks the triangle inequality; link 4's diag(0.002, 0.001, 0.001) is on
#   the boundary (0.001 + 0.001 = 0.002). krondyn warns.
# * The centre-of-mass offsets of links 2, 3, 5, 6 (-1.054, -6.447, 0.566,
#   1.554 m) are far larger than the arm (reach about 1.3 m); they are
#   transcribed unchanged -- see docs/robots.md.
# * The Python model differs from the MATLAB toolbox's models/mdl_stanford.m in
#   two kinematic numbers: a3 = 0.0203 m here (MATLAB: 0) and d6 = 0 here
#   (MATLAB: 0.263 m). This file follows the Python toolbox.
# * The toolbox's default gravity is [0, 0, -9.81] m/s^2, hence g = 9.81.
name: stanford
convention: standard
source: "Stanford arm: Paul (1972) AIM-177 Fig. 2.3 and Paul (1981) Tables 6.5, 6.6; values of roboticstoolbox 1.5.0 models/DH/Stanford.py"
gravity: [0, 0, -g]
parameters:
  g: 9.81
links:
  - joint: revolute
    d: 0.412
    a: 0
    alpha: -pi/2
    mass: 9.29
    com: [0, 0.0175, -0.1105]
    inertia: [0.276, 0.255, 0.071]
    actuator: {gear_ratio: 1, rotor_inertia: 0.953}
  - joint: revolute
    d: 0.154
    a: 0.0
    alpha: pi/2
    mass: 5.01
    com: [0, -1.054, 0]
    inertia: [0.108, 0.018, 0.100]
    actuator: {gear_ratio: 1, rotor_inertia: 2.193}
  - joint: prismatic
    theta: -pi/2
    d: 0
    a: 0.0203
    alpha: 0
    mass: 4.25
    com: [0, 0, -6.447]
    inertia: [2.51, 2.51, 0.006]
    actuator: {gear_ratio: 1, rotor_inertia: 0.782}
  - joint: revolute
    d: 0
    a: 0
    alpha: -pi/2
    mass: 1.08
    com: [0, 0.092, -0.054]
    inertia: [0.002, 0.001, 0.001]
    actuator: {gear_ratio: 1, rotor_inertia: 0.106}
  - joint: revolute
    d: 0
    a: 0
    alpha: pi/2
    mass: 0.630
    com: [0, 0.566, 0.003]
    inertia: [0.003, 0.0004, 0]
    actuator: {gear_ratio: 1, rotor_inertia: 0.097}
  - joint: revolute
    d: 0
    a: 0
    alpha: 0
    mass: 0.51
    com: [0, 0, 1.554]
    inertia: [0.013, 0.013, 0.0003]
    actuator: {gear_ratio: 1, rotor_inertia: 0.020}
