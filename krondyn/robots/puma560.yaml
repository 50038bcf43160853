# Unimation PUMA 560, standard DH, with motors (armature inertia, gear ratio,
# viscous and Coulomb friction).
#
# Numbers: P. Corke and B. Armstrong-Helouvry, "A search for consensus among
# model parameters reported for the PUMA 560 robot", Proc. IEEE Int. Conf.
# Robotics and Automation (ICRA), San Diego, May 1994, pp. 1608-1613 -- exactly
# as the Robotics Toolbox for Python uses them: roboticstoolbox 1.5.0,
# roboticstoolbox/models/DH/Puma560.py, class Puma560 (the same values as the
# MATLAB toolbox's models/mdl_puma560.m, "params of 8/95", except d1, see below).
#
# Units: SI -- m, rad, kg, kg m^2; actuator values are MOTOR-side as in Corke's
# toolbox: rotor_inertia Jm in kg m^2, viscous B in N m s/rad, coulomb
# [Tc+, Tc-] in N m, gear_ratio G = motor rate / joint rate (negative for
# joints 1 and 3). Joint side: G^2 Jm adds to M's diagonal, friction is
# G^2 B qd + |G| Tc(+ or -).
#
# Notes:
# * d1 = 26.45 in (0.67183 m, "from mounting surface to shoulder axis") is the
#   Python toolbox's pedestal; the MATLAB toolbox and most papers use d1 = 0.
#   It moves every frame up by 0.67183 m and changes none of M, C, g.
# * m1 = 0 and I1 = diag(0, 0.35, 0) as in the toolbox: Armstrong et al. found
#   no value for m1, and only I1yy (about the joint-1 axis, which is y of
#   frame 1) enters the dynamics. krondyn warns (zero mass, semi-definite
#   inertia, triangle inequality) but loads the file.
# * Link 3's tensor diag(0.066, 0.086, 0.0125) breaks the triangle inequality
#   (0.066 + 0.0125 < 0.086); krondyn warns.
# * All products of inertia are zero in the toolbox, so the three principal
#   values [xx, yy, zz] below are the whole tensor (about the centre of mass,
#   axes parallel to link frame i).
# * No joint offsets (toolbox offset = 0 for every joint).
# * The toolbox source comments Tc as "for direction [-,+]", but its Link.Tc
#   property documents [Tc+, Tc-] and the positive value comes first:
#   coulomb below is [Tc+, Tc-].
# * The toolbox's default gravity is [0, 0, -9.81] m/s^2, hence g = 9.81.
# * limits: joint position limits of the toolbox (Puma560.py qlim, in degrees:
#   +-160, -45..225, -225..45, -110..170, +-100, +-266). The toolbox gives no
#   velocity or acceleration limits; krondyn excite uses its defaults there
#   (2 rad/s, 10 rad/s^2, see docs/identification.md).
name: puma560
convention: standard
source: "Corke & Armstrong-Helouvry (1994), ICRA, pp. 1608-1613; values of roboticstoolbox 1.5.0 models/DH/Puma560.py"
gravity: [0, 0, -g]
parameters:
  g: 9.81
links:
  - joint: revolute
    limits: {position: [-160*pi/180, 160*pi/180]}
    d: 26.45*0.0254          # 0.67183 m, the pedestal (see the notes)
    a: 0
    alpha: pi/2
    mass: 0
    com: [0, 0, 0]
    inertia: [0, 0.35, 0]
    actuator: {gear_ratio: -62.6111, rotor_inertia: 200.0e-6, viscous: 1.48e-3, coulomb: [0.395, -0.435]}
  - joint: revolute
    limits: {position: [-45*pi/180, 225*pi/180]}
    d: 0
    a: 0.4318
    alpha: 0
    mass: 17.4
    com: [-0.3638, 0.006, 0.2275]
    inertia: [0.13, 0.524, 0.539]
    actuator: {gear_ratio: 107.815, rotor_inertia: 200.0e-6, viscous: 0.817e-3, coulomb: [0.126, -0.071]}
  - joint: revolute
    limits: {position: [-225*pi/180, 45*pi/180]}
    d: 0.15005
    a: 0.0203
    alpha: -pi/2
    mass: 4.8
    com: [-0.0203, -0.0141, 0.070]
    inertia: [0.066, 0.086, 0.0125]
    actuator: {gear_ratio: -53.7063, rotor_inertia: 200.0e-6, viscous: 1.38e-3, coulomb: [0.132, -0.105]}
  - joint: revolute
    limits: {position: [-110*pi/180, 170*pi/180]}
    d: 0.4318
    a: 0
    alpha: pi/2
    mass: 0.82
    com: [0, 0.019, 0]
    inertia: [1.8e-3, 1.3e-3, 1.8e-3]
    actuator: {gear_ratio: 76.0364, rotor_inertia: 33.0e-6, viscous: 71.2e-6, coulomb: [11.2e-3, -16.9e-3]}
  - joint: revolute
    limits: {position: [-100*pi/180, 100*pi/180]}
    d: 0
    a: 0
    alpha: -pi/2
    mass: 0.34
    com: [0, 0, 0]
    inertia: [0.3e-3, 0.4e-3, 0.3e-3]
    actuator: {gear_ratio: 71.923, rotor_inertia: 33.0e-6, viscous: 82.6e-6, coulomb: [9.26e-3, -14.5e-3]}
  - joint: revolute
    limits: {position: [-266*pi/180, 266*pi/180]}
    d: 0
    a: 0
    alpha: 0
    mass: 0.09
    com: [0, 0, 0.032]
    inertia: [0.15e-3, 0.15e-3, 0.04e-3]
    actuator: {gear_ratio: 76.686, rotor_inertia: 33.0e-6, viscous: 36.7e-6, coulomb: [3.96e-3, -10.5e-3]}
