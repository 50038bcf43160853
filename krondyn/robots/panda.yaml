# Franka Emika Panda, 7 DOF, MODIFIED DH (Craig) as published by Franka Emika:
# row i holds alpha_{i-1}, a_{i-1} and theta_i, d_i of joint i; the joint
# variable q_i is added to theta_i. The flange (d = 0.107 m along z7) is not a
# joint and is not included: link 7's data is in frame 7.
#
# Inertial numbers: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano,
# A. De Luca, "Dynamic Identification of the Franka Emika Panda Robot With
# Retrieval of Feasible Parameters Using Penalty-Based Optimization",
# IEEE Robotics and Automation Letters 4(4), 2019 -- the feasible parameters
# retrieved by the paper (its Supplementary Material, Tables VIII and IX),
# transcribed from the authors' repository marcocognetti/FrankaEmikaPandaDynModel,
# file matlab/ConvertDynPars2VREP/DynPars2VREP.m (commit
# 04d453de704a14b47462dcb12f8573a0d0278876): m, CoM_l and Il.
# Kinematics: the same repository, matlab/utils/Load_Franka_DH.m (modified DH).
#
# Units: SI -- m, rad, kg, kg m^2.
# com: centre of mass in link frame i. inertia: [xx, yy, zz, xy, xz, yz], the
# tensor entries about the centre of mass with axes parallel to link frame i
# (the source's "barycentral inertia tensor"; its row order is
# I11, I12, I13, I22, I23, I33 = xx, xy, xz, yy, yz, zz and was reordered here).
# No parallel-axis conversion was needed.
#
# Notes:
# * Friction: the paper's sigmoid model, joint side,
#   tau_f = phi1 / (1 + exp(-phi2 (qd + phi3))) - phi1 / (1 + exp(-phi2 phi3)),
#   with phi1 [N m], phi2 [s/rad], phi3 [rad/s] of its Supplementary Material, Table I
#   (actuator: sigmoid: [phi1, phi2, phi3]; gear ratio 1, no viscous or Coulomb term).
#   No motor inertia is given (the identified parameters are link-side).
# * c1z is 0 in the authors' file; other transcriptions that cite the paper
#   give -0.1750, franka_description gives -0.04762. c1z enters neither M, C
#   nor g (link 1 turns about the vertical z1), so any value gives the same
#   joint-space dynamics -- see docs/robots.md.
# * All seven tensors are positive definite and satisfy the triangle
#   inequality (link 2 only just: margin 1.7e-6 kg m^2).
# * The authors' model uses g0 = 9.80665 m/s^2; this file keeps krondyn's
#   built-in value g = 9.81 m/s^2 (set g to change it).
# * limits: joint position, velocity and acceleration limits of the Franka Control
#   Interface's "Robot and interface specifications" (libfranka: q_min, q_max,
#   kMaxJointVelocity, kMaxJointAcceleration); the positions are also those of
#   franka_description's panda.urdf <limit> elements. Used by krondyn excite.
name: panda
convention: modified
source: "Gaz et al. (2019), IEEE RA-L 4(4), feasible parameters (Suppl. Tables VIII, IX; friction Table I) as in marcocognetti/FrankaEmikaPandaDynModel matlab/ConvertDynPars2VREP/DynPars2VREP.m"
gravity: [0, 0, -g]
parameters:
  g: 9.81
links:
  - name: link1
    limits: {position: [-2.8973, 2.8973], velocity: 2.175, acceleration: 15}
    joint: revolute
    alpha: 0
    a: 0
    d: 0.333
    mass: 4.970684
    com: [3.875e-03, 2.081e-03, 0]
    inertia: [7.0337e-01, 7.0661e-01, 9.1170e-03, -1.3900e-04, 6.7720e-03, 1.9169e-02]
    actuator: {sigmoid: [0.54615, 5.1181, 0.039533]}
  - name: link2
    limits: {position: [-1.7628, 1.7628], velocity: 2.175, acceleration: 7.5}
    joint: revolute
    alpha: -pi/2
    a: 0
    d: 0
    mass: 0.646926
    com: [-3.141e-03, -2.872e-02, 3.495e-03]
    inertia: [7.9620e-03, 2.8110e-02, 2.5995e-02, -3.9250e-03, 1.0254e-02, 7.0400e-04]
    actuator: {sigmoid: [0.87224, 9.0657, 0.025882]}
  - name: link3
    limits: {position: [-2.8973, 2.8973], velocity: 2.175, acceleration: 10}
    joint: revolute
    alpha: pi/2
    a: 0
    d: 0.316
    mass: 3.228604
    com: [2.7518e-02, 3.9252e-02, -6.6502e-02]
    inertia: [3.7242e-02, 3.6155e-02, 1.0830e-02, -4.7610e-03, -1.1396e-02, -1.2805e-02]
    actuator: {sigmoid: [0.64068, 10.136, -0.04607]}
  - name: link4
    limits: {position: [-3.0718, -0.0698], velocity: 2.175, acceleration: 12.5}
    joint: revolute
    alpha: pi/2
    a: 0.0825
    d: 0
    mass: 3.587895
    com: [-5.317e-02, 1.04419e-01, 2.7454e-02]
    inertia: [2.5853e-02, 1.9552e-02, 2.8323e-02, 7.7960e-03, -1.3320e-03, 8.6410e-03]
    actuator: {sigmoid: [1.2794, 5.5903, 0.036194]}
  - name: link5
    limits: {position: [-2.8973, 2.8973], velocity: 2.61, acceleration: 15}
    joint: revolute
    alpha: -pi/2
    a: -0.0825
    d: 0.384
    mass: 1.225946
    com: [-1.1953e-02, 4.1065e-02, -3.8437e-02]
    inertia: [3.5549e-02, 2.9474e-02, 8.6270e-03, -2.1170e-03, -4.0370e-03, 2.2900e-04]
    actuator: {sigmoid: [0.83904, 8.3469, 0.026226]}
  - name: link6
    limits: {position: [-0.0175, 3.7525], velocity: 2.61, acceleration: 20}
    joint: revolute
    alpha: pi/2
    a: 0
    d: 0
    mass: 1.666555
    com: [6.0149e-02, -1.4117e-02, -1.0517e-02]
    inertia: [1.9640e-03, 4.3540e-03, 5.4330e-03, 1.0900e-04, -1.1580e-03, 3.4100e-04]
    actuator: {sigmoid: [0.30301, 17.133, -0.021047]}
  - name: link7
    limits: {position: [-2.8973, 2.8973], velocity: 2.61, acceleration: 20}
    joint: revolute
    alpha: pi/2
    a: 0.088
    d: 0
    mass: 7.35522e-01
    com: [1.0517e-02, -4.252e-03, 6.1597e-02]
    inertia: [1.2516e-02, 1.0027e-02, 4.8150e-03, -4.2800e-04, -1.1960e-03, -7.4100e-04]
    actuator: {sigmoid: [0.56489, 10.336, 0.0035526]}
