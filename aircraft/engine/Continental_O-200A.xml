<?xml version="1.0"?>
<!--
  Continental O-200-A, written for this project from published facts.

  Facts (FAA Type Certificate Data Sheet E-252 and Continental's O-200 operator's manual):
    rated power          100 hp at 2750 rpm (sea level, full throttle)
    displacement         201 in^3, 4 cylinders, horizontally opposed, 4-stroke
    bore x stroke        4.0625 in x 3.875 in
    compression ratio    7.0 : 1
    fuel                 80/87 avgas; specific fuel consumption about 0.43 lb/(hp h) at rich
                         cruise (operator's manual fuel-flow curves)
  Modelling choices (JSBSim FGPiston):
    idle rpm             600 (manual's ground idle 500-600)
    manifold pressure    10 inHg closed throttle, 28.5 inHg wide open at sea level
                         (unsupercharged: ambient less the intake loss)
    volumetric eff.      0.80, a typical value for an air-cooled carburetted engine; JSBSim
                         calibrates its power curve so that maxhp is reached at maxrpm at
                         sea level full throttle.
-->
<piston_engine name="Continental O-200-A">
  <minmp unit="INHG"> 10.0 </minmp>
  <maxmp unit="INHG"> 28.5 </maxmp>
  <displacement unit="IN3"> 201.0 </displacement>
  <maxhp> 100.0 </maxhp>
  <cycles> 4.0 </cycles>
  <idlerpm> 600.0 </idlerpm>
  <maxrpm> 2750.0 </maxrpm>
  <bore unit="IN"> 4.0625 </bore>
  <stroke unit="IN"> 3.875 </stroke>
  <cylinders> 4 </cylinders>
  <compression-ratio> 7.0 </compression-ratio>
  <volumetric-efficiency> 0.80 </volumetric-efficiency>
  <sparkfaildrop> 0.1 </sparkfaildrop>
  <bsfc> 0.43 </bsfc>
</piston_engine>
