#!/usr/bin/python3
"""Writes tests/data/urdf/ur5e_description/: a vendor-style UR5e-class ROS package for the URDF importer's tests.

The layout and the URDF idioms are those of a robot vendor's description package (ros-industrial
ur_description): a package.xml, urdf/ with three variants of one arm (COLLADA, OBJ and STL visual meshes),
meshes/visual/ and meshes/collision/ (STL), a `world` root link, the massless `base_link`, the `base` side
link and `tool0` without inertials, a continuous wrist joint, and <transmission>, <gazebo> and
<ros2_control> tags that a simulator of the arm alone does not use. Kinematics and masses are the UR5e's
published DH parameters and link masses; the meshes are low-poly cylinders written here (binary and ASCII
STL, OBJ, COLLADA), identical in shape across the formats:

- the COLLADA files are in millimetres (<unit meter="0.001">), Z_UP, with their geometry placed by a node
  translation, so an importer must apply the unit and the node transform (and, as ROS tools do, ignore
  the up axis) to recover the STL's vertices;
- the OBJ variant's base mesh is in millimetres and the URDF scales it by 0.001;
- the STL variant's wrist_1 visual is ASCII STL.

It also writes panda_like.urdf beside OUT_DIR: a 7-joint arm with the Franka Emika Panda's published
kinematics (the joint origins of franka_description), joint limits and approximate link masses, in primitive
cylinders, for the importer's redundant-arm tests.

Usage: /usr/bin/python3 tools/make_vendor_urdf.py [OUT_DIR]  (default tests/data/urdf/ur5e_description)
"""
import math
import os
import struct
import sys

PACKAGE = "ur5e_description"

# UR5e DH parameters (m), Universal Robots' "DH parameters for calculations of kinematics and dynamics".
D1, A2, A3, D4, D5, D6 = 0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996
# (link, mass kg) from the same page; the base mass is ur_description's placeholder.
MASSES = {"base_link_inertia": 4.0, "shoulder_link": 3.761, "upper_arm_link": 8.058,
          "forearm_link": 2.846, "wrist_1_link": 1.37, "wrist_2_link": 1.3, "wrist_3_link": 0.365}
# Joints: name, parent, child, xyz, rpy, type, (lower, upper), effort N·m, velocity rad/s.
PI = math.pi
JOINTS = [
    ("shoulder_pan_joint", "base_link_inertia", "shoulder_link", (0, 0, D1), (0, 0, 0), "revolute",
     (-2 * PI, 2 * PI), 150, PI),
    ("shoulder_lift_joint", "shoulder_link", "upper_arm_link", (0, 0, 0), (PI / 2, 0, 0), "revolute",
     (-2 * PI, 2 * PI), 150, PI),
    ("elbow_joint", "upper_arm_link", "forearm_link", (A2, 0, 0), (0, 0, 0), "revolute", (-PI, PI), 150, PI),
    ("wrist_1_joint", "forearm_link", "wrist_1_link", (A3, 0, D4), (0, 0, 0), "revolute",
     (-2 * PI, 2 * PI), 28, PI),
    ("wrist_2_joint", "wrist_1_link", "wrist_2_link", (0, -D5, 0), (PI / 2, 0, 0), "revolute",
     (-2 * PI, 2 * PI), 28, PI),
    ("wrist_3_joint", "wrist_2_link", "wrist_3_link", (0, D6, 0), (PI / 2, PI, PI), "continuous", None, 28,
     PI),
]

# Each link's shape in its own frame: cylinders (radius, (x0,y0,z0), (x1,y1,z1)) from end to end.
SHAPES = {
    "base": [(0.075, (0, 0, 0), (0, 0, 0.09))],
    "shoulder": [(0.06, (0, 0, -0.07), (0, 0, 0.07))],
    "upperarm": [(0.06, (0, 0, 0.07), (0, 0, 0.2)), (0.045, (0, 0, 0.138), (A2, 0, 0.138)),
                 (0.055, (A2, 0, 0.08), (A2, 0, 0.19))],
    "forearm": [(0.038, (0, 0, 0.007), (A3, 0, 0.007)), (0.045, (A3, 0, 0.0), (A3, 0, 0.12))],
    "wrist1": [(0.045, (0, 0, -0.06), (0, 0, 0.06))],
    "wrist2": [(0.045, (0, 0, -0.06), (0, 0, 0.06))],
    "wrist3": [(0.04, (0, 0, -0.05), (0, 0, 0.0))],
}
# Collision meshes: one cylinder of each shape (MuJoCo collides with a mesh's convex hull, and the hull
# of a whole link would reach into the links two joints away).
COLLISION_PART = {"upperarm": 1}
LINK_SHAPE = {"base_link_inertia": "base", "shoulder_link": "shoulder", "upper_arm_link": "upperarm",
              "forearm_link": "forearm", "wrist_1_link": "wrist1", "wrist_2_link": "wrist2",
              "wrist_3_link": "wrist3"}
DAE_OFFSET_MM = (0.0, 0.0, 10.0)  # the COLLADA node translation; vertices are stored shifted by −offset


def cylinder(radius, start, end, segments):
    """Triangles (outward, counter-clockwise) of a closed cylinder from start to end."""
    s = [float(c) for c in start]
    e = [float(c) for c in end]
    axis = [e[i] - s[i] for i in range(3)]
    length = math.sqrt(sum(a * a for a in axis))
    w = [a / length for a in axis]
    helper = [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0]
    u = cross(helper, w)
    n = math.sqrt(sum(x * x for x in u))
    u = [x / n for x in u]
    v = cross(w, u)
    ring = []
    for k in range(segments):
        a = 2 * math.pi * k / segments
        ring.append([radius * (math.cos(a) * u[i] + math.sin(a) * v[i]) for i in range(3)])
    bottom = [[s[i] + r[i] for i in range(3)] for r in ring]
    top = [[e[i] + r[i] for i in range(3)] for r in ring]
    triangles = []
    for k in range(segments):
        j = (k + 1) % segments
        triangles.append((bottom[k], bottom[j], top[j]))
        triangles.append((bottom[k], top[j], top[k]))
        triangles.append((e, top[k], top[j]))
        triangles.append((s, bottom[j], bottom[k]))
    return triangles


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def normal(t):
    n = cross([t[1][i] - t[0][i] for i in range(3)], [t[2][i] - t[0][i] for i in range(3)])
    length = math.sqrt(sum(x * x for x in n)) or 1.0
    return [x / length for x in n]


def shape_triangles(name, segments):
    triangles = []
    for radius, start, end in SHAPES[name]:
        triangles += cylinder(radius, start, end, segments)
    return triangles


def collision_triangles(name, segments):
    radius, start, end = SHAPES[name][COLLISION_PART.get(name, 0)]
    return cylinder(radius, start, end, segments)


def write_binary_stl(path, triangles):
    with open(path, "wb") as f:
        f.write(b"pvsim make_vendor_urdf.py".ljust(80, b" "))
        f.write(struct.pack("<I", len(triangles)))
        for t in triangles:
            f.write(struct.pack("<3f", *normal(t)))
            for vertex in t:
                f.write(struct.pack("<3f", *vertex))
            f.write(b"\0\0")


def write_ascii_stl(path, triangles):
    with open(path, "w") as f:
        f.write("solid pvsim\n")
        for t in triangles:
            f.write("  facet normal %.9g %.9g %.9g\n    outer loop\n" % tuple(normal(t)))
            for vertex in t:
                f.write("      vertex %.9g %.9g %.9g\n" % tuple(vertex))
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid pvsim\n")


def indexed(triangles):
    """Shared vertices and index triples."""
    vertices, index, faces = [], {}, []
    for t in triangles:
        face = []
        for vertex in t:
            key = tuple(round(c, 12) for c in vertex)
            if key not in index:
                index[key] = len(vertices)
                vertices.append(vertex)
            face.append(index[key])
        faces.append(face)
    return vertices, faces


def write_obj(path, triangles, scale=1.0):
    vertices, faces = indexed(triangles)
    with open(path, "w") as f:
        f.write("# pvsim make_vendor_urdf.py%s\n" % (" (millimetres)" if scale != 1.0 else ""))
        for vertex in vertices:
            f.write("v %.9g %.9g %.9g\n" % tuple(c * scale for c in vertex))
        for face in faces:
            f.write("f %d %d %d\n" % tuple(i + 1 for i in face))


def write_collada(path, name, triangles):
    vertices, faces = indexed(triangles)
    positions = " ".join("%.9g" % (1000.0 * vertex[i] - DAE_OFFSET_MM[i]) for vertex in vertices
                         for i in range(3))
    indices = " ".join(str(i) for face in faces for i in face)
    with open(path, "w") as f:
        f.write(f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>
    <contributor><authoring_tool>pvsim make_vendor_urdf.py</authoring_tool></contributor>
    <unit name="millimeter" meter="0.001"/>
    <up_axis>Z_UP</up_axis>
  </asset>
  <library_geometries>
    <geometry id="{name}-mesh" name="{name}">
      <mesh>
        <source id="{name}-positions">
          <float_array id="{name}-positions-array" count="{3 * len(vertices)}">{positions}</float_array>
          <technique_common>
            <accessor source="#{name}-positions-array" count="{len(vertices)}" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="{name}-vertices"><input semantic="POSITION" source="#{name}-positions"/></vertices>
        <triangles count="{len(faces)}">
          <input semantic="VERTEX" source="#{name}-vertices" offset="0"/>
          <p>{indices}</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene" name="scene">
      <node id="{name}" name="{name}">
        <translate>{DAE_OFFSET_MM[0]:g} {DAE_OFFSET_MM[1]:g} {DAE_OFFSET_MM[2]:g}</translate>
        <instance_geometry url="#{name}-mesh"/>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
""")


def cylinder_inertia(mass, radius, length):
    side = mass * (3 * radius * radius + length * length) / 12.0
    return side, side, 0.5 * mass * radius * radius


def fmt(values):
    return " ".join("%.17g" % v for v in values)


def link_xml(link, variant):
    shape = LINK_SHAPE[link]
    mass = MASSES[link]
    radius, start, end = SHAPES[shape][0]
    ixx, iyy, izz = cylinder_inertia(mass, radius, 0.12)
    centre = [0.5 * (a + b) for a, b in zip(start, end)]
    if variant == "dae":
        visual = f'package://{PACKAGE}/meshes/visual/{shape}.dae'
        scale = ""
    elif variant == "obj":
        visual = f"../meshes/visual/{shape}_mm.obj" if shape == "base" else f"../meshes/visual/{shape}.obj"
        scale = ' scale="0.001 0.001 0.001"' if shape == "base" else ""
    else:
        suffix = "_ascii" if shape == "wrist1" else ""
        visual = f"package://{PACKAGE}/meshes/visual/{shape}{suffix}.stl"
        scale = ""
    collision = (f"package://{PACKAGE}/meshes/collision/{shape}.stl" if variant == "dae"
                 else f"../meshes/collision/{shape}.stl")
    colour = "accent" if shape in ("shoulder", "wrist2") else "grey"
    return f"""  <link name="{link}">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="{visual}"{scale}/></geometry>
      <material name="{colour}"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="{collision}"/></geometry>
    </collision>
    <inertial>
      <origin xyz="{fmt(centre)}" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>
    </inertial>
  </link>
"""


def joint_xml(name, parent, child, xyz, rpy, kind, limits, effort, velocity):
    limit = (f'<limit lower="{limits[0]:.17g}" upper="{limits[1]:.17g}" effort="{effort}" '
             f'velocity="{velocity:.17g}"/>' if limits else
             f'<limit effort="{effort}" velocity="{velocity:.17g}"/>')
    return f"""  <joint name="{name}" type="{kind}">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>
    <axis xyz="0 0 1"/>
    {limit}
    <dynamics damping="0" friction="0"/>
  </joint>
"""


def fixed_xml(name, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0)):
    return f"""  <joint name="{name}" type="fixed">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>
  </joint>
"""


def urdf_text(variant):
    tool0 = ('  <link name="tool0">\n    <!-- a massless frame with a zero inertia, as some vendors write it -->\n'
             '    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
             '</inertial>\n  </link>\n' if variant == "obj" else '  <link name="tool0"/>\n')
    parts = [f"""<?xml version="1.0"?>
<!-- Generated by tools/make_vendor_urdf.py: a vendor-style UR5e-class arm ({variant.upper()} visual meshes).
     UR5e DH kinematics and link masses; low-poly cylinder meshes; test data for pvsim's URDF importer. -->
<robot name="ur5e_{variant}">
  <material name="grey"><color rgba="0.7 0.7 0.72 1"/></material>
  <material name="accent"><color rgba="0.2 0.4 0.8 1"/></material>
  <link name="world"/>
""", fixed_xml("world_joint", "world", "base_link"), '  <link name="base_link"/>\n',
             fixed_xml("base_link-base_link_inertia", "base_link", "base_link_inertia", rpy=(0, 0, PI))]
    for joint in JOINTS:
        parts.append(link_xml(joint[1], variant))
        parts.append(joint_xml(*joint))
    parts.append(link_xml("wrist_3_link", variant))
    parts += [fixed_xml("base_link-base_fixed_joint", "base_link", "base", rpy=(0, 0, PI)),
              '  <!-- ROS-Industrial base frame: a massless side link -->\n  <link name="base"/>\n',
              fixed_xml("wrist_3-flange", "wrist_3_link", "flange", rpy=(0, -PI / 2, -PI / 2)),
              '  <link name="flange"/>\n',
              fixed_xml("flange-tool0", "flange", "tool0", rpy=(PI / 2, 0, PI / 2)), tool0]
    for joint in JOINTS:
        parts.append(f"""  <transmission name="{joint[0]}_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="{joint[0]}"><hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface></joint>
    <actuator name="{joint[0]}_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
""")
    parts.append("""  <gazebo reference="base_link"><selfCollide>false</selfCollide></gazebo>
  <gazebo><plugin name="gazebo_ros2_control" filename="libgazebo_ros2_control.so"/></gazebo>
  <ros2_control name="ur5e" type="system">
    <hardware><plugin>mock_components/GenericSystem</plugin></hardware>
    <joint name="shoulder_pan_joint"><command_interface name="position"/><state_interface name="position"/></joint>
  </ros2_control>
</robot>
""")
    return "".join(parts)


# Panda joints: origin xyz, rpy (franka_description), limits (rad), effort N·m, velocity rad/s, child mass kg.
PANDA = [
    ((0, 0, 0.333), (0, 0, 0), (-2.8973, 2.8973), 87, 2.175, 3.06),
    ((0, 0, 0), (-PI / 2, 0, 0), (-1.7628, 1.7628), 87, 2.175, 2.34),
    ((0, -0.316, 0), (PI / 2, 0, 0), (-2.8973, 2.8973), 87, 2.175, 2.36),
    ((0.0825, 0, 0), (PI / 2, 0, 0), (-3.0718, -0.0698), 87, 2.175, 2.38),
    ((-0.0825, 0.384, 0), (-PI / 2, 0, 0), (-2.8973, 2.8973), 12, 2.61, 2.43),
    ((0, 0, 0), (PI / 2, 0, 0), (-0.0175, 3.7525), 12, 2.61, 3.5),
    ((0.088, 0, 0), (PI / 2, 0, 0), (-2.8973, 2.8973), 12, 2.61, 1.47),
]


def panda_like_text():
    parts = ["""<?xml version="1.0"?>
<!-- Generated by tools/make_vendor_urdf.py: a 7-joint Panda-like arm (Franka Emika Panda kinematics and joint
     limits, approximate masses, primitive cylinders); test data for pvsim's URDF importer. -->
<robot name="panda_like">
  <link name="world"/>
""", fixed_xml("world_joint", "world", "panda_link0"), """  <link name="panda_link0">
    <visual><geometry><cylinder radius="0.09" length="0.2"/></geometry></visual>
    <inertial><origin xyz="0 0 0.1"/><mass value="2.9"/>
      <inertia ixx="0.0155" ixy="0" ixz="0" iyy="0.0155" iyz="0" izz="0.0117"/></inertial>
  </link>
"""]
    for k, (xyz, rpy, limits, effort, velocity, mass) in enumerate(PANDA, start=1):
        parent, child = f"panda_link{k - 1}", f"panda_link{k}"
        parts.append(joint_xml(f"panda_joint{k}", parent, child, xyz, rpy, "revolute", limits, effort,
                               velocity))
        ixx, iyy, izz = cylinder_inertia(mass, 0.06, 0.15)
        # The wrist links' origins sit 0.088 m apart (link 5 and link 6 share one): spheres of 0.04 m
        # there keep link 5 and link 7, which MuJoCo does not exclude as parent and child, apart in
        # every posture; longer cylinders would always overlap (a self-collision at every pose).
        collision = ('<sphere radius="0.04"/>' if k >= 5 else
                     '<cylinder radius="0.05" length="0.12"/>')
        parts.append(f"""  <link name="{child}">
    <visual><geometry><cylinder radius="0.06" length="0.15"/></geometry></visual>
    <collision><geometry>{collision}</geometry></collision>
    <inertial><mass value="{mass}"/>
      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/></inertial>
  </link>
""")
    parts += [fixed_xml("panda_joint8", "panda_link7", "panda_link8", xyz=(0, 0, 0.107)),
              '  <link name="panda_link8"/>\n',
              fixed_xml("panda_hand_joint", "panda_link8", "tool0", rpy=(0, 0, -PI / 4)),
              '  <link name="tool0"/>\n</robot>\n']
    return "".join(parts)


def main():
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "tests", "data", "urdf", PACKAGE)
    for folder in ("urdf", "meshes/visual", "meshes/collision"):
        os.makedirs(os.path.join(out, folder), exist_ok=True)
    with open(os.path.join(out, "package.xml"), "w") as f:
        f.write(f"""<?xml version="1.0"?>
<package format="3">
  <name>{PACKAGE}</name>
  <version>0.0.1</version>
  <description>Vendor-style UR5e-class description for pvsim's URDF importer tests (generated by
    tools/make_vendor_urdf.py).</description>
  <maintainer email="pvsim@example.org">pvsim</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <export><build_type>ament_cmake</build_type></export>
</package>
""")
    for shape in SHAPES:
        visual = shape_triangles(shape, 24)
        visual_dir = os.path.join(out, "meshes", "visual")
        write_binary_stl(os.path.join(visual_dir, shape + ".stl"), visual)
        write_obj(os.path.join(visual_dir, shape + ".obj"), visual)
        write_collada(os.path.join(visual_dir, shape + ".dae"), shape, visual)
        write_binary_stl(os.path.join(out, "meshes", "collision", shape + ".stl"),
                         collision_triangles(shape, 8))
    write_obj(os.path.join(out, "meshes", "visual", "base_mm.obj"), shape_triangles("base", 24), 1000.0)
    write_ascii_stl(os.path.join(out, "meshes", "visual", "wrist1_ascii.stl"), shape_triangles("wrist1", 24))
    for variant in ("dae", "obj", "stl"):
        with open(os.path.join(out, "urdf", f"ur5e_{variant}.urdf"), "w") as f:
            f.write(urdf_text(variant))
    with open(os.path.join(os.path.dirname(os.path.abspath(out)), "panda_like.urdf"), "w") as f:
        f.write(panda_like_text())


if __name__ == "__main__":
    main()
