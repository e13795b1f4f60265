<?xml version="1.0"?>
<!--
  Inputs through which a wind model adds rotational gusts to the AFC UAS.

  JSBSim's own atmosphere/p-turb-rad_sec, q-turb-rad_sec and r-turb-rad_sec are computed by
  its turbulence models and cannot be written from outside. These properties take their
  place for an external wind field: the aerodynamic damping terms of the aircraft use the
  body rates relative to the air,

      p_rel = velocities/p-aero-rad_sec - aero/gust/p-rad_sec   (likewise q and r),

  so a field whose air rotates at r_g about the body z axis (half the vorticity of a vortex
  seen by the aircraft) is felt as a yaw-rate gust. Body axes, radians per second.
-->
<system name="Rotational gust inputs">
  <property value="0.0"> aero/gust/p-rad_sec </property>
  <property value="0.0"> aero/gust/q-rad_sec </property>
  <property value="0.0"> aero/gust/r-rad_sec </property>
</system>
