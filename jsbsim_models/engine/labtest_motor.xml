<?xml version="1.0"?>
<!-- flightlab test aircraft motor: an electric motor of 110 kW (147.5 hp) shaft power. -->
<electric_engine name="labtest_motor">
  <power unit="WATTS"> 110000 </power>
</electric_engine>
