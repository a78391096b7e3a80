#!/usr/bin/env python3
"""Writes config/robot/alma_c.urdf, the project's own ALMA C description (see docs/robot.md).

Every figure below is listed with its source or assumption in docs/robot.md. Inertias are those of solid
primitives (box, cylinder along the link, sphere) of the stated mass and size, about the link CoM.
Run: python3 config/robot/generate_alma_c.py > config/robot/alma_c.urdf
"""

G = 9.81


def box(m, x, y, z):
    return (m / 12 * (y * y + z * z), m / 12 * (x * x + z * z), m / 12 * (x * x + y * y))


def cyl_z(m, r, h):
    return (m / 12 * (3 * r * r + h * h), m / 12 * (3 * r * r + h * h), m / 2 * r * r)


def sphere(m, r):
    i = 2.0 / 5.0 * m * r * r
    return (i, i, i)


def f(x):
    return f"{x:.6g}"


def v3(v):
    return " ".join(f(x) for x in v)


out = []


def link(name, mass=None, com=(0, 0, 0), inertia=None, collisions=()):
    out.append(f'  <link name="{name}">')
    if mass is not None:
        ixx, iyy, izz = inertia
        out.append("    <inertial>")
        out.append(f'      <origin xyz="{v3(com)}" rpy="0 0 0"/>')
        out.append(f'      <mass value="{f(mass)}"/>')
        out.append(f'      <inertia ixx="{f(ixx)}" ixy="0" ixz="0" iyy="{f(iyy)}" iyz="0" izz="{f(izz)}"/>')
        out.append("    </inertial>")
    for xyz, geom in collisions:
        out.append("    <collision>")
        out.append(f'      <origin xyz="{v3(xyz)}" rpy="0 0 0"/>')
        out.append(f"      <geometry>{geom}</geometry>")
        out.append("    </collision>")
    out.append("  </link>")


def joint(name, kind, parent, child, xyz, axis=None, lower=None, upper=None, effort=None, velocity=None):
    out.append(f'  <joint name="{name}" type="{kind}">')
    out.append(f'    <parent link="{parent}"/>')
    out.append(f'    <child link="{child}"/>')
    out.append(f'    <origin xyz="{v3(xyz)}" rpy="0 0 0"/>')
    if axis is not None:
        out.append(f'    <axis xyz="{v3(axis)}"/>')
        out.append(f'    <limit lower="{f(lower)}" upper="{f(upper)}" effort="{f(effort)}" velocity="{f(velocity)}"/>')
    out.append("  </joint>")


# ---- base -------------------------------------------------------------------------------------------
BASE_MASS = 33.0
BASE_BOX = (0.58, 0.24, 0.18)
BASE_COM = (0.0, 0.0, 0.02)
link("base", BASE_MASS, BASE_COM, box(BASE_MASS, *BASE_BOX),
     [((0, 0, 0), f'<box size="{v3(BASE_BOX)}"/>')])

# ---- legs -------------------------------------------------------------------------------------------
HIP_X, HIP_Y = 0.30, 0.10          # HAA axis position in B
HFE_DX, HFE_DY = 0.06, 0.085       # HFE relative to HAA (forward/backward, outward)
THIGH_LEN, KFE_DY = 0.30, 0.06     # KFE relative to HFE
SHANK_LEN = 0.35                   # foot centre relative to KFE
FOOT_R = 0.03
HIP_MASS, THIGH_MASS, SHANK_MASS, FOOT_MASS = 1.6, 1.9, 0.6, 0.1
LEG_EFFORT, LEG_VEL = 80.0, 7.5
HAA_RANGE_LEFT = (-0.72, 0.49)     # positive rotation about +x moves a left foot outward
HFE_RANGE = (-2.0, 2.0)
KFE_RANGE_FRONT = (-2.7, 0.1)      # front knees point backward ("X" stance like ANYmal C)
KFE_RANGE_HIND = (-0.1, 2.7)

for leg, sx, sy in (("LF", 1, 1), ("RF", 1, -1), ("LH", -1, 1), ("RH", -1, -1)):
    haa_range = HAA_RANGE_LEFT if sy > 0 else (-HAA_RANGE_LEFT[1], -HAA_RANGE_LEFT[0])
    kfe_range = KFE_RANGE_FRONT if sx > 0 else KFE_RANGE_HIND
    joint(f"{leg}_HAA", "revolute", "base", f"{leg}_HIP", (sx * HIP_X, sy * HIP_Y, 0.0), (1, 0, 0),
          *haa_range, LEG_EFFORT, LEG_VEL)
    link(f"{leg}_HIP", HIP_MASS, (sx * 0.04, sy * 0.04, 0.0), cyl_z(HIP_MASS, 0.05, 0.10),
         [((sx * 0.04, sy * 0.04, 0.0), '<cylinder radius="0.05" length="0.10"/>')])
    joint(f"{leg}_HFE", "revolute", f"{leg}_HIP", f"{leg}_THIGH", (sx * HFE_DX, sy * HFE_DY, 0.0), (0, 1, 0),
          *HFE_RANGE, LEG_EFFORT, LEG_VEL)
    link(f"{leg}_THIGH", THIGH_MASS, (0.0, sy * 0.03, -0.10), cyl_z(THIGH_MASS, 0.04, THIGH_LEN),
         [((0.0, sy * 0.03, -THIGH_LEN / 2), f'<cylinder radius="0.04" length="{f(THIGH_LEN)}"/>')])
    joint(f"{leg}_KFE", "revolute", f"{leg}_THIGH", f"{leg}_SHANK", (0.0, sy * KFE_DY, -THIGH_LEN), (0, 1, 0),
          *kfe_range, LEG_EFFORT, LEG_VEL)
    link(f"{leg}_SHANK", SHANK_MASS, (0.0, 0.0, -0.15), cyl_z(SHANK_MASS, 0.02, SHANK_LEN),
         [((0.0, 0.0, -SHANK_LEN / 2), f'<cylinder radius="0.02" length="{f(SHANK_LEN - 2 * FOOT_R)}"/>')])
    joint(f"{leg}_FOOT_JOINT", "fixed", f"{leg}_SHANK", f"{leg}_FOOT", (0.0, 0.0, -SHANK_LEN))
    link(f"{leg}_FOOT", FOOT_MASS, (0, 0, 0), sphere(FOOT_MASS, FOOT_R),
         [((0, 0, 0), f'<sphere radius="{f(FOOT_R)}"/>')])

# ---- arm (6 DoF, front top of the base; zero configuration points straight up) -------------------------
MOUNT = (0.22, 0.0, BASE_BOX[2] / 2)
# name, axis, offset from parent joint, child link, mass, com, inertia, collision, lower, upper, effort, velocity
arm = [
    ("ARM_SH_ROT", (0, 0, 1), MOUNT, "ARM_SHOULDER", 1.8, (0, 0, 0.04), cyl_z(1.8, 0.06, 0.08),
     ((0, 0, 0.04), '<cylinder radius="0.06" length="0.08"/>'), -2.9, 2.9, 60.0, 4.0),
    ("ARM_SH_FLE", (0, 1, 0), (0, 0, 0.08), "ARM_UPPER_ARM", 2.2, (0, 0, 0.20), cyl_z(2.2, 0.045, 0.45),
     ((0, 0, 0.225), '<cylinder radius="0.045" length="0.45"/>'), -2.0, 2.0, 80.0, 3.5),
    ("ARM_EL_FLE", (0, 1, 0), (0, 0, 0.45), "ARM_FOREARM", 1.0, (0, 0, 0.10), cyl_z(1.0, 0.035, 0.20),
     ((0, 0, 0.10), '<cylinder radius="0.035" length="0.20"/>'), -2.6, 2.6, 40.0, 4.0),
    ("ARM_EL_ROT", (0, 0, 1), (0, 0, 0.20), "ARM_FOREARM_DISTAL", 0.8, (0, 0, 0.10), cyl_z(0.8, 0.03, 0.20),
     ((0, 0, 0.10), '<cylinder radius="0.03" length="0.20"/>'), -2.9, 2.9, 20.0, 5.0),
    ("ARM_WR_FLE", (0, 1, 0), (0, 0, 0.20), "ARM_WRIST", 0.5, (0, 0, 0.03), cyl_z(0.5, 0.03, 0.06),
     ((0, 0, 0.03), '<cylinder radius="0.03" length="0.06"/>'), -2.0, 2.0, 10.0, 6.0),
    ("ARM_WR_ROT", (0, 0, 1), (0, 0, 0.06), "ARM_GRIPPER", 0.7, (0, 0, 0.04), box(0.7, 0.08, 0.08, 0.08),
     # a push tool: a slim shaft behind the ARM_EE sphere, so that only the sphere touches a surface approached at
     # up to 90 degrees off the tool axis (the planner's contact point is ARM_EE)
     ((0, 0, 0.035), '<cylinder radius="0.022" length="0.07"/>'), -2.9, 2.9, 10.0, 6.0),
]
parent = "base"
for name, axis, xyz, child, m, com, inertia, coll, lo, hi, eff, vel in arm:
    joint(name, "revolute", parent, child, xyz, axis, lo, hi, eff, vel)
    link(child, m, com, inertia, [coll])
    parent = child
joint("ARM_ELBOW_JOINT", "fixed", "ARM_UPPER_ARM", "ARM_ELBOW", (0, 0, 0.45))
# The elbow housing: a sphere of the upper arm's radius at the elbow axis, the shape the planner's ARM_ELBOW contact
# assumes (a sphere at the frame, gap (2.13) minus its radius). Without it the upper arm's flat end cap touched a
# panel with its rim, 1.4 cm short of where the planner put the contact, so its planned pushes did not land.
link("ARM_ELBOW", collisions=[((0, 0, 0), '<sphere radius="0.045"/>')])
joint("ARM_EE_JOINT", "fixed", "ARM_GRIPPER", "ARM_EE", (0, 0, 0.08))
link("ARM_EE", collisions=[((0, 0, 0), '<sphere radius="0.025"/>')])

print('<?xml version="1.0"?>')
print("<!-- ALMA C: ANYmal C-class quadruped with a 6-DoF arm. Generated by config/robot/generate_alma_c.py;")
print("     every figure and its source or assumption is in docs/robot.md. -->")
print('<robot name="alma_c">')
print("\n".join(out))
print("</robot>")
