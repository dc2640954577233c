<?xml version="1.0" encoding="UTF-8"?>
<commonRoad timeStepSize="0.1" commonRoadVersion="2020a" author="umbra" affiliation="umbra tests" source="hand-written" benchmarkID="ZAM_Lenient-1_1_T-1" date="2025-01-01">
  <scenarioTags>
    <urban/>
  </scenarioTags>
  <location>
    <geoNameId>-999</geoNameId>
    <gpsLatitude>999</gpsLatitude>
    <gpsLongitude>999</gpsLongitude>
  </location>
  <lanelet id="1">
    <laneletType>urban</laneletType>
    <rightBound>
      <point><x>0</x><y>-3.5</y></point>
      <point><x>50</x><y>-3.5</y></point>
    </rightBound>
    <leftBound>
      <point><x>0</x><y>0</y></point>
      <point><x>50</x><y>0</y></point>
    </leftBound>
  </lanelet>
  <planningProblem id="100">
    <goalState>
      <position><lanelet ref="1"/></position>
      <time><intervalStart>0</intervalStart><intervalEnd>50</intervalEnd></time>
    </goalState>
    <initialState>
      <time><exact>0</exact></time>
      <slipAngle><exact>0</exact></slipAngle>
      <orientation><exact>0</exact></orientation>
      <yawRate><exact>0</exact></yawRate>
      <velocity><exact>8</exact></velocity>
      <position><point><x>5</x><y>-1.75</y></point></position>
    </initialState>
  </planningProblem>
  <dynamicObstacle id="11">
    <trajectory>
      <state><time><exact>1</exact></time><velocity><exact>10</exact></velocity><orientation><exact>3.1416</exact></orientation><position><point><x>44</x><y>1.75</y></point></position></state>
      <state><time><exact>2</exact></time><velocity><exact>10</exact></velocity><orientation><exact>3.1416</exact></orientation><position><point><x>43</x><y>1.75</y></point></position></state>
    </trajectory>
    <initialState>
      <velocity><exact>10</exact></velocity>
      <time><exact>0</exact></time>
      <orientation><exact>3.1416</exact></orientation>
      <position><point><x>45</x><y>1.75</y></point></position>
    </initialState>
    <shape><rectangle><length>4.5</length><width>1.8</width></rectangle></shape>
    <type>car</type>
  </dynamicObstacle>
  <staticObstacle id="10">
    <initialState>
      <time><exact>0</exact></time>
      <orientation><exact>0</exact></orientation>
      <position><point><x>40</x><y>-1.75</y></point></position>
    </initialState>
    <shape><rectangle><length>4.5</length><width>1.8</width></rectangle></shape>
    <type>parkedVehicle</type>
  </staticObstacle>
</commonRoad>
