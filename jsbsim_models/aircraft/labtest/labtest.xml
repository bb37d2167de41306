<?xml version="1.0"?>
<!--
  flightlab "labtest": a minimal single-engine aircraft for testing the lab's own JSBSim root.
  Linear aerodynamics with a tabulated stall, an electric motor and a fixed-pitch propeller.
  Not a model of any real aeroplane. Units as JSBSim's XML: ft, in, lbs, slug ft^2, rad.
  Leading edge of the MAC: x = 85.25 in (AERORP 100 in minus cbar/4).
-->
<fdm_config name="labtest" version="2.0" release="ALPHA">
  <fileheader>
    <author>flightlab</author>
    <filecreationdate>2026-12-13</filecreationdate>
    <description>flightlab lab-root test aircraft</description>
  </fileheader>
  <metrics>
    <wingarea unit="FT2"> 172 </wingarea>
    <wingspan unit="FT"> 36 </wingspan>
    <chord unit="FT"> 4.9167 </chord>
    <htailarea unit="FT2"> 22 </htailarea>
    <htailarm unit="FT"> 15 </htailarm>
    <vtailarea unit="FT2"> 16 </vtailarea>
    <vtailarm unit="FT"> 15 </vtailarm>
    <location name="AERORP" unit="IN"> <x> 100 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="EYEPOINT" unit="IN"> <x> 80 </x> <y> -15 </y> <z> 30 </z> </location>
    <location name="VRP" unit="IN"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
  </metrics>
  <mass_balance>
    <ixx unit="SLUG*FT2"> 1000 </ixx>
    <iyy unit="SLUG*FT2"> 1400 </iyy>
    <izz unit="SLUG*FT2"> 2200 </izz>
    <ixz unit="SLUG*FT2"> 0 </ixz>
    <emptywt unit="LBS"> 1650 </emptywt>
    <location name="CG" unit="IN"> <x> 98 </x> <y> 0 </y> <z> 0 </z> </location>
    <pointmass name="ballast">
      <weight unit="LBS"> 250 </weight>
      <location unit="IN"> <x> 98 </x> <y> 0 </y> <z> 0 </z> </location>
    </pointmass>
    <pointmass name="payload">
      <weight unit="LBS"> 200 </weight>
      <location unit="IN"> <x> 98 </x> <y> 0 </y> <z> 0 </z> </location>
    </pointmass>
  </mass_balance>
  <ground_reactions>
    <contact type="BOGEY" name="NOSE">
      <location unit="IN"> <x> 40 </x> <y> 0 </y> <z> -50 </z> </location>
      <static_friction> 0.8 </static_friction> <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.02 </rolling_friction>
      <spring_coeff unit="LBS/FT"> 1800 </spring_coeff> <damping_coeff unit="LBS/FT/SEC"> 600 </damping_coeff>
      <max_steer unit="DEG"> 10 </max_steer> <brake_group> NONE </brake_group> <retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="LEFT_MAIN">
      <location unit="IN"> <x> 110 </x> <y> -45 </y> <z> -50 </z> </location>
      <static_friction> 0.8 </static_friction> <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.02 </rolling_friction>
      <spring_coeff unit="LBS/FT"> 5400 </spring_coeff> <damping_coeff unit="LBS/FT/SEC"> 1600 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer> <brake_group> LEFT </brake_group> <retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="RIGHT_MAIN">
      <location unit="IN"> <x> 110 </x> <y> 45 </y> <z> -50 </z> </location>
      <static_friction> 0.8 </static_friction> <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.02 </rolling_friction>
      <spring_coeff unit="LBS/FT"> 5400 </spring_coeff> <damping_coeff unit="LBS/FT/SEC"> 1600 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer> <brake_group> RIGHT </brake_group> <retractable>0</retractable>
    </contact>
  </ground_reactions>
  <propulsion>
    <engine file="labtest_motor">
      <location unit="IN"> <x> 20 </x> <y> 0 </y> <z> 0 </z> </location>
      <thruster file="labtest_prop">
        <location unit="IN"> <x> 10 </x> <y> 0 </y> <z> 0 </z> </location>
        <sense> 1 </sense>
        <p_factor> 0 </p_factor>
      </thruster>
    </engine>
  </propulsion>
  <flight_control name="labtest FCS">
    <channel name="Pitch">
      <summer name="fcs/pitch-trim-sum">
        <input>fcs/elevator-cmd-norm</input>
        <input>fcs/pitch-trim-cmd-norm</input>
        <clipto> <min> -1 </min> <max> 1 </max> </clipto>
      </summer>
      <aerosurface_scale name="fcs/elevator-control">
        <input>fcs/pitch-trim-sum</input>
        <range> <min> -0.35 </min> <max> 0.35 </max> </range>
        <output>fcs/elevator-pos-rad</output>
      </aerosurface_scale>
    </channel>
    <channel name="Roll">
      <aerosurface_scale name="fcs/left-aileron-control">
        <input>fcs/aileron-cmd-norm</input>
        <range> <min> -0.3 </min> <max> 0.3 </max> </range>
        <output>fcs/left-aileron-pos-rad</output>
      </aerosurface_scale>
      <aerosurface_scale name="fcs/right-aileron-control">
        <input>fcs/aileron-cmd-norm</input>
        <range> <min> 0.3 </min> <max> -0.3 </max> </range>
        <output>fcs/right-aileron-pos-rad</output>
      </aerosurface_scale>
    </channel>
    <channel name="Yaw">
      <aerosurface_scale name="fcs/rudder-control">
        <input>fcs/rudder-cmd-norm</input>
        <range> <min> -0.3 </min> <max> 0.3 </max> </range>
        <output>fcs/rudder-pos-rad</output>
      </aerosurface_scale>
    </channel>
  </flight_control>
  <aerodynamics>
    <axis name="LIFT">
      <function name="aero/force/lift_alpha">
        <description>Lift from alpha, stall at 16 deg</description>
        <product>
          <property>aero/qbar-psf</property> <property>metrics/Sw-sqft</property>
          <table>
            <independentVar>aero/alpha-rad</independentVar>
            <tableData>
              -0.50  -1.00
              -0.20  -0.75
               0.00   0.25
               0.28   1.65
               0.35   1.30
               0.60   1.00
               1.57   0.00
            </tableData>
          </table>
        </product>
      </function>
      <function name="aero/force/lift_q">
        <product>
          <property>aero/qbar-psf</property> <property>metrics/Sw-sqft</property>
          <property>aero/ci2vel</property> <property>velocities/q-aero-rad_sec</property>
          <value> 3.8 </value>
        </product>
      </function>
      <function name="aero/force/lift_elevator">
        <product>
          <property>aero/qbar-psf</property> <property>metrics/Sw-sqft</property>
          <property>fcs/elevator-pos-rad</property> <value> -0.40 </value>
        </product>
      </function>
    </axis>
    <axis name="DRAG">
      <function name="aero/force/drag">
        <description>Drag polar CD = 0.030 + 0.055 CL_alpha^2 (CL_alpha from the lift table)</description>
        <product>
          <property>aero/qbar-psf</property> <property>metrics/Sw-sqft</property>
          <sum>
            <value> 0.030 </value>
            <product>
              <value> 0.055 </value>
              <table>
                <independentVar>aero/alpha-rad</independentVar>
                <tableData>
                  -0.50  1.00
                  -0.20  0.5625
                   0.00  0.0625
                   0.28  2.7225
                   0.35  3.5
                   0.60  6.0
                   1.57  20.0
                </tableData>
              </table>
            </product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="SIDE">
      <function name="aero/force/side">
        <product>
          <property>aero/qbar-psf</property> <property>metrics/Sw-sqft</property>
          <sum>
            <product> <property>aero/beta-rad</property> <value> -0.40 </value> </product>
            <product> <property>fcs/rudder-pos-rad</property> <value> 0.15 </value> </product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="ROLL">
      <function name="aero/moment/roll">
        <product>
          <property>aero/qbar-psf</property> <property>metrics/Sw-sqft</property> <property>metrics/bw-ft</property>
          <sum>
            <product> <property>aero/beta-rad</property> <value> -0.08 </value> </product>
            <product> <property>aero/bi2vel</property> <property>velocities/p-aero-rad_sec</property> <value> -0.47 </value> </product>
            <product> <property>aero/bi2vel</property> <property>velocities/r-aero-rad_sec</property> <value> 0.10 </value> </product>
            <product> <property>fcs/left-aileron-pos-rad</property> <value> 0.17 </value> </product>
            <product> <property>fcs/rudder-pos-rad</property> <value> 0.01 </value> </product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/moment/pitch">
        <product>
          <property>aero/qbar-psf</property> <property>metrics/Sw-sqft</property> <property>metrics/cbarw-ft</property>
          <sum>
            <value> 0.03 </value>
            <product> <property>aero/alpha-rad</property> <value> -0.80 </value> </product>
            <product> <property>aero/ci2vel</property> <property>velocities/q-aero-rad_sec</property> <value> -12.0 </value> </product>
            <product> <property>aero/ci2vel</property> <property>aero/alphadot-rad_sec</property> <value> -4.0 </value> </product>
            <product> <property>fcs/elevator-pos-rad</property> <value> -1.20 </value> </product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/moment/yaw">
        <product>
          <property>aero/qbar-psf</property> <property>metrics/Sw-sqft</property> <property>metrics/bw-ft</property>
          <sum>
            <product> <property>aero/beta-rad</property> <value> 0.07 </value> </product>
            <product> <property>aero/bi2vel</property> <property>velocities/r-aero-rad_sec</property> <value> -0.10 </value> </product>
            <product> <property>aero/bi2vel</property> <property>velocities/p-aero-rad_sec</property> <value> -0.03 </value> </product>
            <product> <property>fcs/left-aileron-pos-rad</property> <value> -0.005 </value> </product>
            <product> <property>fcs/rudder-pos-rad</property> <value> -0.07 </value> </product>
          </sum>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
