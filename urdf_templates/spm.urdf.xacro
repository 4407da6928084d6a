<?xml version="1.0"?>
<!--
  Spherical parallel manipulator (3-RRR), Wu, Caro, Bai, Kepler 2014: the coaxial (unlimited-roll, gamma = 0)
  architecture with sliding units on a circular guide, or the general one (gamma > 0, motors on the base).

  Kinematic tree and frames: docs/conventions.md, 'The kinematic tree and the loop cut' (identical to the programmatic Pinocchio model):
    base -(leg{i}_theta)- leg{i}_P -(leg{i}_psi)- leg{i}_distal -(leg{i}_xi)- platform (i = 1)
    with P = slider (coaxial) or proximal (general)
                                                                                 / leg{i}_stub (i = 2, 3, negligible inertia)
    closure{i}_platform (on platform) and closure{i}_stub (on leg{i}_stub), i = 2, 3: loop-closure frames.
  All joint axes pass through O, the origin of every link frame.

  Instantiate by hand (defaults: design ID-I with its derived mass model, docs/model.md):
    xacro spm.urdf.xacro alpha1:=47.2 alpha2:=91.7 beta:=88.4 a:=0.012 R:=0.1659 > spm.urdf
    xacro spm.urdf.xacro architecture:=general gamma:=54.7356 alpha1:=90 alpha2:=90 beta:=54.7356 ... > eye.urdf
  The mass arguments are NOT recomputed from the geometry: when changing the geometry by hand, pass the
  masses too (`spm-pin urdf export` does, from spm_pin.inertia.mass_properties).

  Units: angles in degrees (alpha1, alpha2, beta, gamma), everything else SI (m, kg, kg m^2, rad).
  Body frames of the inertias (docs/conventions.md, 'Body frames'):
    platform: the platform link frame; COM at (platform_com_x, _y, _z), derived model (0, 0, R cos beta).
    distal:   e_x = (0, sin E, cos E), e_y = (0, -cos E, sin E), e_z = (1, 0, 0) in its link frame,
              E = pi - gamma - a1 - a2/2; COM at (distal_com_x, _y, _z) in that body frame.
    slider / proximal: e_x = (0, sin H, cos H), e_y = (0, -cos H, sin H), e_z = (1, 0, 0) in its link frame,
              H = pi - gamma - a1/2; COM at (slider_com_x, _y, _z) in that body frame.
  Inertia tensors are about the COM in the body frame; off-diagonal terms default to 0 (principal axes).
-->
<robot name="spm" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <!-- ============================== design (Eq. 19, Eq. 2) ============================== -->
  <xacro:arg name="architecture" default="coaxial"/>  <!-- coaxial | general -->
  <xacro:arg name="gamma" default="0"/>       <!-- base pyramid half-angle [deg] (general) -->
  <xacro:arg name="alpha1" default="47.2"/>    <!-- proximal link angle [deg] -->
  <xacro:arg name="alpha2" default="91.7"/>    <!-- distal link angle [deg] -->
  <xacro:arg name="beta" default="88.4"/>      <!-- platform half-angle [deg] -->
  <xacro:arg name="a" default="0.012"/>        <!-- side of the links' square section [m] -->
  <xacro:arg name="R" default="0.1659"/>       <!-- radius of the links' mid-curve [m] -->

  <!-- ====================== mass properties (ID-I, derived model, Sec. 5.2) ====================== -->
  <xacro:arg name="platform_mass" default="1.6826618724083078"/>
  <xacro:arg name="platform_com_x" default="0"/>  <!-- COM in the platform frame [m] -->
  <xacro:arg name="platform_com_y" default="0"/>
  <xacro:arg name="platform_com_z" default="0.004632199864240057"/>
  <xacro:arg name="platform_ixx" default="0.005789482694245982"/>
  <xacro:arg name="platform_iyy" default="0.005789482694245982"/>
  <xacro:arg name="platform_izz" default="0.011568869417257514"/>
  <xacro:arg name="platform_ixy" default="0"/>
  <xacro:arg name="platform_ixz" default="0"/>
  <xacro:arg name="platform_iyz" default="0"/>
  <xacro:arg name="distal_mass" default="0.30014093984136236"/>
  <xacro:arg name="distal_com_x" default="0.14881689202913703"/>  <!-- COM in the distal body frame [m] -->
  <xacro:arg name="distal_com_y" default="0"/>
  <xacro:arg name="distal_com_z" default="0"/>
  <xacro:arg name="distal_ixx" default="0.0015564045046194185"/>
  <xacro:arg name="distal_iyy" default="7.52644866872617e-05"/>
  <xacro:arg name="distal_izz" default="0.0016244656087504874"/>
  <xacro:arg name="distal_ixy" default="0"/>
  <xacro:arg name="distal_ixz" default="0"/>
  <xacro:arg name="distal_iyz" default="0"/>
  <xacro:arg name="slider_mass" default="2.1"/>
  <xacro:arg name="slider_com_x" default="0.15202457683437554"/>  <!-- COM in the slider body frame [m] -->
  <xacro:arg name="slider_com_y" default="0.06641790450118887"/>
  <xacro:arg name="slider_com_z" default="0"/>
  <xacro:arg name="slider_ixx" default="0.00084"/>
  <xacro:arg name="slider_iyy" default="0.00084"/>
  <xacro:arg name="slider_izz" default="0.00084"/>
  <xacro:arg name="slider_ixy" default="0"/>
  <xacro:arg name="slider_ixz" default="0"/>
  <xacro:arg name="slider_iyz" default="0"/>
  <!-- the stubs of legs 2, 3 stand for the platform, whose mass leg 1 carries. Exactly massless stubs
       (stub_mass:=0 stub_inertia:=0: no inertial) make the tree's joint-space inertia singular in the
       leg2_xi/leg3_xi rows, and Pinocchio's aba / constraintDynamics then return NaN; the default is a
       negligible inertia about O (COM at O, so gravity does no work on it). -->
  <xacro:arg name="stub_mass" default="1e-08"/>
  <xacro:arg name="stub_inertia" default="1e-10"/>  <!-- isotropic, about O [kg m^2] -->

  <!-- ==================================== model options ==================================== -->
  <xacro:arg name="joint_limit" default="6.283185307179586"/>  <!-- |q| limit of every revolute [rad] -->
  <xacro:arg name="joint_effort" default="100"/>
  <xacro:arg name="joint_velocity" default="100"/>
  <xacro:arg name="distal_segments" default="12"/>    <!-- boxes along a distal link -->
  <xacro:arg name="proximal_segments" default="8"/>   <!-- boxes along a proximal link -->
  <xacro:arg name="guide_segments" default="36"/>     <!-- boxes of the circular guide -->
  <xacro:arg name="platform_thickness" default="0.006"/>  <!-- of the visual plate [m] -->

  <!-- ==================================== derived values ==================================== -->
  <xacro:property name="a1" value="${radians(float($(arg alpha1)))}" lazy_eval="false"/>
  <xacro:property name="a2" value="${radians(float($(arg alpha2)))}" lazy_eval="false"/>
  <xacro:property name="b" value="${radians(float($(arg beta)))}" lazy_eval="false"/>
  <xacro:property name="R" value="${float($(arg R))}" lazy_eval="false"/>
  <xacro:property name="side" value="${float($(arg a))}" lazy_eval="false"/>
  <xacro:property name="coaxial" value="${'$(arg architecture)' == 'coaxial'}" lazy_eval="false"/>
  <xacro:property name="g" value="${radians(float($(arg gamma)))}" lazy_eval="false"/>
  <xacro:property name="prox" value="${'slider' if coaxial else 'proximal'}" lazy_eval="false"/>
  <!-- xi joint origin roll: eps = gamma + alpha1 + alpha2 + beta - pi -->
  <xacro:property name="eps" value="${g + a1 + a2 + b - pi}" lazy_eval="false"/>
  <!-- polar angles (from +z, in the leg's y-z plane) of u, v0, w_ref and of the body-frame e_x axes -->
  <xacro:property name="pol_u" value="${pi - g}" lazy_eval="false"/>
  <xacro:property name="pol_v" value="${pi - g - a1}" lazy_eval="false"/>
  <xacro:property name="pol_w" value="${pi - g - a1 - a2}" lazy_eval="false"/>
  <xacro:property name="H" value="${pi - g - a1 / 2}" lazy_eval="false"/>
  <xacro:property name="E" value="${pi - g - a1 - a2 / 2}" lazy_eval="false"/>
  <xacro:property name="lim" value="${float($(arg joint_limit))}" lazy_eval="false"/>
  <xacro:property name="n_distal" value="${int($(arg distal_segments))}" lazy_eval="false"/>
  <xacro:property name="n_proximal" value="${int($(arg proximal_segments))}" lazy_eval="false"/>
  <xacro:property name="n_guide" value="${int($(arg guide_segments))}" lazy_eval="false"/>
  <xacro:property name="z_guide" value="${-R * cos(a1)}" lazy_eval="false"/>
  <xacro:property name="r_guide" value="${R * sin(a1)}" lazy_eval="false"/>
  <xacro:property name="z_floor" value="${-1.35 * R}" lazy_eval="false"/>
  <xacro:property name="z_plat" value="${R * cos(b)}" lazy_eval="false"/>
  <xacro:property name="r_plat" value="${R * sin(b)}" lazy_eval="false"/>
  <xacro:property name="t_plat" value="${float($(arg platform_thickness))}" lazy_eval="false"/>
  <xacro:property name="stub_m" value="${float($(arg stub_mass))}" lazy_eval="false"/>
  <xacro:property name="stub_I" value="${float($(arg stub_inertia))}" lazy_eval="false"/>

  <!-- ================================= argument checks ================================= -->
  <xacro:macro name="require" params="cond msg">
    <xacro:unless value="${cond}">
      <xacro:property name="_failed" value="${xacro.fatal('spm.urdf.xacro: ' + msg)}" lazy_eval="false"/>
    </xacro:unless>
  </xacro:macro>
  <xacro:require cond="${'$(arg architecture)' in ('coaxial', 'general')}" msg="architecture must be coaxial or general"/>
  <xacro:require cond="${(coaxial and g == 0) or (not coaxial and 0 &lt; g &lt; pi / 2)}"
                 msg="gamma must be 0 (coaxial) or lie in (0, 90) deg (general)"/>
  <xacro:require cond="${0 &lt; a1 &lt; pi}" msg="alpha1 must lie in (0, 180) deg"/>
  <xacro:require cond="${0 &lt; a2 &lt; pi}" msg="alpha2 must lie in (0, 180) deg"/>
  <xacro:require cond="${0 &lt; b &lt;= pi / 2 + 1e-9}" msg="beta must lie in (0, 90] deg"/>
  <xacro:require cond="${R &gt; 0 and 0 &lt; side &lt; R}" msg="need 0 &lt; a &lt; R"/>
  <xacro:require cond="${float($(arg platform_mass)) &gt; 0 and float($(arg distal_mass)) &gt; 0 and float($(arg slider_mass)) &gt; 0}"
                 msg="masses must be &gt; 0"/>
  <xacro:require cond="${(stub_m == 0 and stub_I == 0) or (stub_m &gt; 0 and stub_I &gt; 0)}"
                 msg="stub_mass and stub_inertia must both be &gt; 0, or both 0 (massless stubs)"/>
  <xacro:require cond="${n_distal &gt;= 1 and n_proximal &gt;= 1 and n_guide &gt;= 3}" msg="segment counts too small"/>

  <!-- ==================================== materials ==================================== -->
  <material name="base_grey"><color rgba="0.55 0.55 0.58 1"/></material>
  <material name="platform_gold"><color rgba="0.85 0.65 0.13 1"/></material>
  <material name="platform_mark"><color rgba="0.25 0.18 0.05 1"/></material>
  <material name="leg1_link"><color rgba="0.85 0.22 0.20 1"/></material>
  <material name="leg1_carriage"><color rgba="0.50 0.10 0.10 1"/></material>
  <material name="leg2_link"><color rgba="0.20 0.72 0.30 1"/></material>
  <material name="leg2_carriage"><color rgba="0.08 0.40 0.15 1"/></material>
  <material name="leg3_link"><color rgba="0.22 0.38 0.88 1"/></material>
  <material name="leg3_carriage"><color rgba="0.10 0.18 0.50 1"/></material>

  <!-- ============================== geometry helper macros ============================== -->
  <!-- one primitive as visual and collision -->
  <xacro:macro name="shape" params="xyz rpy mat *geom">
    <visual>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><xacro:insert_block name="geom"/></geometry>
      <material name="${mat}"/>
    </visual>
    <collision>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><xacro:insert_block name="geom"/></geometry>
    </collision>
  </xacro:macro>

  <!-- A curved link of square section `side` on radius R in the link's y-z plane (x = 0), from polar
       angle p0 to p1 (measured from +z), as n boxes; boxes lo..hi-1 (recursive bisection, so the
       recursion depth is log2(n)). Box k at polar angle p has its local x radial, y tangential:
       origin R (0, sin p, cos p), rpy (pi/2, p - pi/2, pi/2) (a frame with columns (0, sin p, cos p),
       (0, -cos p, sin p), (1, 0, 0)). In a link body frame of polar angle X (e_x at polar X, e_y at
       X - pi/2) this is the box at angle s = X - p: (R cos s, R sin s, 0) with rpy (0, 0, s). -->
  <xacro:macro name="arc_boxes" params="lo hi n p0 p1 mat">
    <xacro:if value="${hi - lo == 1}">
      <xacro:property name="p" value="${p0 + (lo + 0.5) * (p1 - p0) / n}"/>
      <visual>
        <origin xyz="0 ${R * sin(p)} ${R * cos(p)}" rpy="${pi / 2} ${p - pi / 2} ${pi / 2}"/>
        <geometry><box size="${side} ${R * fabs(p1 - p0) / n + side / 2} ${side}"/></geometry>
        <material name="${mat}"/>
      </visual>
      <collision>
        <origin xyz="0 ${R * sin(p)} ${R * cos(p)}" rpy="${pi / 2} ${p - pi / 2} ${pi / 2}"/>
        <geometry><box size="${side} ${R * fabs(p1 - p0) / n + side / 2} ${side}"/></geometry>
      </collision>
    </xacro:if>
    <xacro:if value="${hi - lo &gt; 1}">
      <xacro:arc_boxes lo="${lo}" hi="${(lo + hi) // 2}" n="${n}" p0="${p0}" p1="${p1}" mat="${mat}"/>
      <xacro:arc_boxes lo="${(lo + hi) // 2}" hi="${hi}" n="${n}" p0="${p0}" p1="${p1}" mat="${mat}"/>
    </xacro:if>
  </xacro:macro>

  <!-- the circular guide: n boxes on the circle of radius r_guide at z_guide, boxes lo..hi-1 -->
  <xacro:macro name="ring_boxes" params="lo hi n">
    <xacro:if value="${hi - lo == 1}">
      <xacro:property name="t" value="${2 * pi * (lo + 0.5) / n}"/>
      <visual>
        <origin xyz="${r_guide * cos(t)} ${r_guide * sin(t)} ${z_guide}" rpy="0 0 ${t}"/>
        <geometry><box size="${side} ${2 * pi * r_guide / n + side / 2} ${side}"/></geometry>
        <material name="base_grey"/>
      </visual>
      <collision>
        <origin xyz="${r_guide * cos(t)} ${r_guide * sin(t)} ${z_guide}" rpy="0 0 ${t}"/>
        <geometry><box size="${side} ${2 * pi * r_guide / n + side / 2} ${side}"/></geometry>
      </collision>
    </xacro:if>
    <xacro:if value="${hi - lo &gt; 1}">
      <xacro:ring_boxes lo="${lo}" hi="${(lo + hi) // 2}" n="${n}"/>
      <xacro:ring_boxes lo="${(lo + hi) // 2}" hi="${hi}" n="${n}"/>
    </xacro:if>
  </xacro:macro>

  <!-- a support column of the guide at azimuth t, from the floor to the guide -->
  <xacro:macro name="column" params="t">
    <xacro:shape xyz="${r_guide * cos(t)} ${r_guide * sin(t)} ${(z_floor + z_guide) / 2}" rpy="0 0 0" mat="base_grey">
      <cylinder radius="${side / 2}" length="${z_guide - z_floor}"/>
    </xacro:shape>
  </xacro:macro>

  <!-- an edge of the platform triangle, its midpoint at azimuth m (inradius r_plat / 2) -->
  <xacro:macro name="platform_edge" params="m">
    <xacro:shape xyz="${r_plat / 2 * cos(m)} ${r_plat / 2 * sin(m)} ${z_plat}" rpy="0 0 ${m}" mat="platform_gold">
      <box size="${side} ${r_plat * sqrt(3) + side} ${side}"/>
    </xacro:shape>
  </xacro:macro>

  <!-- inertial at the COM, inertia about the COM in the body frame given by rpy. The slider and distal
       body frames have columns (0, sin X, cos X), (0, -cos X, sin X), (1, 0, 0) (X = H or E), which is
       exactly rpy = (pi/2, X - pi/2, pi/2) for every X. (The extraction roll = yaw = atan2(sin X, 0),
       pitch = atan2(-cos X, |sin X|) agrees for sin X != 0 but gives a frame turned by pi about e_x
       when sin X == 0.0, e.g. E for alpha1 = 115, alpha2 = 130 deg.) -->
  <xacro:macro name="body_inertial" params="xyz rpy m ixx iyy izz ixy ixz iyz">
    <inertial>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <mass value="${float(m)}"/>
      <inertia ixx="${float(ixx)}" iyy="${float(iyy)}" izz="${float(izz)}"
               ixy="${float(ixy)}" ixz="${float(ixz)}" iyz="${float(iyz)}"/>
    </inertial>
  </xacro:macro>

  <!-- the same, with the COM (cx, cy, cz) given in a link body frame of polar angle X -->
  <xacro:macro name="link_inertial" params="X cx cy cz m ixx iyy izz ixy ixz iyz">
    <xacro:body_inertial m="${m}" rpy="${pi / 2} ${X - pi / 2} ${pi / 2}"
        xyz="${float(cz)} ${float(cx) * sin(X) - float(cy) * cos(X)} ${float(cx) * cos(X) + float(cy) * sin(X)}"
        ixx="${ixx}" iyy="${iyy}" izz="${izz}" ixy="${ixy}" ixz="${ixz}" iyz="${iyz}"/>
  </xacro:macro>

  <!-- a motor of the general architecture: a cylinder on the axis u of polar angle pol_u, outside the sphere -->
  <xacro:macro name="motor" params="eta">
    <xacro:property name="r_m" value="${R + 2.5 * side}"/>
    <xacro:shape xyz="${-sin(eta) * r_m * sin(pol_u)} ${cos(eta) * r_m * sin(pol_u)} ${r_m * cos(pol_u)}"
        rpy="${-pol_u} 0 ${eta}" mat="base_grey">
      <cylinder radius="${1.5 * side}" length="${3 * side}"/>
    </xacro:shape>
  </xacro:macro>

  <xacro:macro name="revolute" params="name parent child rpy axis">
    <joint name="${name}" type="revolute">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="0 0 0" rpy="${rpy}"/>
      <axis xyz="${axis}"/>
      <limit lower="${-lim}" upper="${lim}" effort="${float($(arg joint_effort))}" velocity="${float($(arg joint_velocity))}"/>
    </joint>
  </xacro:macro>

  <!-- ======================================== base ======================================== -->
  <link name="base">
    <xacro:if value="${coaxial}">
      <!-- central post along the z axis (the u axis), from the floor up to the proximal links' lower end R u -->
      <xacro:shape xyz="0 0 ${(z_floor - R) / 2}" rpy="0 0 0" mat="base_grey">
        <cylinder radius="${side}" length="${-R - z_floor}"/>
      </xacro:shape>
      <!-- floor plate -->
      <xacro:shape xyz="0 0 ${z_floor - side / 4}" rpy="0 0 0" mat="base_grey">
        <cylinder radius="${r_guide + 2 * side}" length="${side / 2}"/>
      </xacro:shape>
      <!-- circular guide of radius R sin(alpha1) at z = -R cos(alpha1), and its three columns -->
      <xacro:ring_boxes lo="0" hi="${n_guide}" n="${n_guide}"/>
      <xacro:column t="${pi / 6}"/>
      <xacro:column t="${5 * pi / 6}"/>
      <xacro:column t="${3 * pi / 2}"/>
    </xacro:if>
    <xacro:unless value="${coaxial}">
      <!-- the three motors on their axes u_i, and a floor plate below them -->
      <xacro:motor eta="0"/>
      <xacro:motor eta="${2 * pi / 3}"/>
      <xacro:motor eta="${4 * pi / 3}"/>
      <xacro:property name="z_base" value="${(R + 4 * side) * cos(pol_u) - side}"/>
      <xacro:shape xyz="0 0 ${z_base}" rpy="0 0 0" mat="base_grey">
        <cylinder radius="${(R + 4 * side) * sin(pol_u) + 2 * side}" length="${side / 2}"/>
      </xacro:shape>
    </xacro:unless>
  </link>

  <!-- ======================================== legs ======================================== -->
  <!-- leg i at eta (rad); all link frames coincide with the leg coordinates when q = 0 -->
  <xacro:macro name="leg" params="i eta">
    <xacro:revolute name="leg${i}_theta" parent="base" child="leg${i}_${prox}" rpy="0 0 ${eta}"
        axis="0 ${sin(g)} ${-cos(g)}"/>

    <!-- proximal body: the proximal link from u to v0 (with, when coaxial, its carriage on the guide at R v0) -->
    <link name="leg${i}_${prox}">
      <xacro:link_inertial m="$(arg slider_mass)" X="${H}"
          cx="$(arg slider_com_x)" cy="$(arg slider_com_y)" cz="$(arg slider_com_z)"
          ixx="$(arg slider_ixx)" iyy="$(arg slider_iyy)" izz="$(arg slider_izz)"
          ixy="$(arg slider_ixy)" ixz="$(arg slider_ixz)" iyz="$(arg slider_iyz)"/>
      <xacro:if value="${coaxial}">
        <xacro:shape xyz="0 ${r_guide} ${z_guide}" rpy="0 0 0" mat="leg${i}_carriage">
          <box size="${3 * side} ${2.5 * side} ${2.5 * side}"/>
        </xacro:shape>
      </xacro:if>
      <xacro:arc_boxes lo="0" hi="${n_proximal}" n="${n_proximal}" p0="${pol_u}" p1="${pol_v}" mat="leg${i}_link"/>
    </link>

    <xacro:revolute name="leg${i}_psi" parent="leg${i}_${prox}" child="leg${i}_distal" rpy="0 0 0"
        axis="0 ${sin(g + a1)} ${-cos(g + a1)}"/>

    <!-- distal curved link from v0 to w_ref -->
    <link name="leg${i}_distal">
      <xacro:link_inertial m="$(arg distal_mass)" X="${E}"
          cx="$(arg distal_com_x)" cy="$(arg distal_com_y)" cz="$(arg distal_com_z)"
          ixx="$(arg distal_ixx)" iyy="$(arg distal_iyy)" izz="$(arg distal_izz)"
          ixy="$(arg distal_ixy)" ixz="$(arg distal_ixz)" iyz="$(arg distal_iyz)"/>
      <xacro:arc_boxes lo="0" hi="${n_distal}" n="${n_distal}" p0="${pol_v}" p1="${pol_w}" mat="leg${i}_link"/>
    </link>

    <xacro:if value="${i == 1}">
      <xacro:revolute name="leg${i}_xi" parent="leg${i}_distal" child="platform" rpy="${eps} 0 0"
          axis="0 ${sin(b)} ${cos(b)}"/>
    </xacro:if>
    <xacro:unless value="${i == 1}">
      <xacro:revolute name="leg${i}_xi" parent="leg${i}_distal" child="leg${i}_stub" rpy="${eps} 0 0"
          axis="0 ${sin(b)} ${cos(b)}"/>
      <!-- (nearly) massless stub: its frame is Q Rz(eta_i) when the loop is closed -->
      <link name="leg${i}_stub">
        <xacro:if value="${stub_m &gt; 0}">
          <xacro:body_inertial xyz="0 0 0" rpy="0 0 0" m="${stub_m}" ixx="${stub_I}" iyy="${stub_I}" izz="${stub_I}"
              ixy="0" ixz="0" iyz="0"/>
        </xacro:if>
      </link>
      <joint name="closure${i}_stub_joint" type="fixed">
        <parent link="leg${i}_stub"/>
        <child link="closure${i}_stub"/>
        <origin xyz="0 0 ${z_plat}" rpy="0 0 0"/>
      </joint>
      <link name="closure${i}_stub"/>
      <joint name="closure${i}_platform_joint" type="fixed">
        <parent link="platform"/>
        <child link="closure${i}_platform"/>
        <origin xyz="0 0 ${z_plat}" rpy="0 0 ${eta}"/>
      </joint>
      <link name="closure${i}_platform"/>
    </xacro:unless>
  </xacro:macro>

  <xacro:leg i="1" eta="0"/>
  <xacro:leg i="2" eta="${2 * pi / 3}"/>
  <xacro:leg i="3" eta="${4 * pi / 3}"/>

  <!-- ====================================== platform ====================================== -->
  <!-- link frame = Q; equilateral triangle of circumradius R sin(beta) in the plane z = R cos(beta),
       vertices at R w_i* (azimuths 90, 210, 330 deg) -->
  <link name="platform">
    <xacro:body_inertial m="$(arg platform_mass)" rpy="0 0 0"
        xyz="${float($(arg platform_com_x))} ${float($(arg platform_com_y))} ${float($(arg platform_com_z))}"
        ixx="$(arg platform_ixx)" iyy="$(arg platform_iyy)" izz="$(arg platform_izz)"
        ixy="$(arg platform_ixy)" ixz="$(arg platform_ixz)" iyz="$(arg platform_iyz)"/>
    <xacro:platform_edge m="${5 * pi / 6}"/>
    <xacro:platform_edge m="${3 * pi / 2}"/>
    <xacro:platform_edge m="${pi / 6}"/>
    <xacro:shape xyz="0 0 ${z_plat}" rpy="0 0 0" mat="platform_gold">
      <cylinder radius="${r_plat / 2}" length="${t_plat}"/>
    </xacro:shape>
    <!-- marker along the platform x axis (shows the torsion) -->
    <xacro:shape xyz="${r_plat / 4} 0 ${z_plat + t_plat / 2 + side / 4}" rpy="0 0 0" mat="platform_mark">
      <box size="${r_plat / 2} ${side / 2} ${side / 2}"/>
    </xacro:shape>
  </link>
</robot>
