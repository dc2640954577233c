<?xml version="1.0" encoding="UTF-8"?>
<commonRoad timeStepSize="0.1" commonRoadVersion="2020a" author="umbra" affiliation="umbra tests" source="hand-written" benchmarkID="ZAM_Bad-1_1_T-1" date="2025-01-01">
  <location>
    <geoNameId>-999</geoNameId>
    <gpsLatitude>999</gpsLatitude>
    <gpsLongitude>999</gpsLongitude>
  </location>
  <scenarioTags>
    <urban/>
  </scenarioTags>
  <lanelet id="1">
    <leftBound>
      <point><x>0</x><y>0</y></point>
      <point><x>50</x><y>0</y></point>
    </leftBound>
    <rightBound>
      <point><x>0</x><y>-3.5</y></point>
      <point><x>50</x><y>-3.5</y></point>
    </rightBound>
    <laneletType>urban</laneletType>
  </lanelet>
  <lanelet id="2">
    <leftBound>
      <point><x>50</x><y>0</y></point>
      <point><x>0</x><y>0</y></point>
    </leftBound>
    <rightBound>
      <point><x>50</x><y>3