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
      <point><x>50</x><y>3.5</y></point>
      <point><x>0</x><y>3.5</y></point>
    </rightBound>
    <laneletType>urban</laneletType>
  </lanelet>
  <staticObstacle id="10">
    <type>parkedVehicle</type>
    <shape><rectangle><length>4.5</length><width>1.8</width></rectangle></shape>
    <initialState>
      <position><point><x>nan</x><y>-1.75</y></point></position>
      <orientation><exact>0</exact></orientation>
      <time><exact>0</exact></time>
    </initialState>
  </staticObstacle>
  <dynamicObstacle id="11">
    <type>car</type>
    <shape><rectangle><length>4.5</length><width>1.8</width></rectangle></shape>
    <initialState>
      <position><point><x>45</x><y>1.75</y></point></position>
      <orientation><exact>3.1416</exact></orientation>
      <time><exact>0</exact></time>
      <velocity><exact>10</exact></velocity>
    </initialState>
    <trajectory>
      <state><position><point><x>44</x><y>1.75</y></point></position><orientation><exact>3.1416</exact></orientation><time><exact>1</exact></time><velocity><exact>10</exact></velocity></state>
      <state><position><point><x>43</x><y>1.75</y></point></position><orientation><exact>3.1416</exact></orientation><time><exact>2</exact></time><velocity><exact>10</exact></velocity></state>
      <state><position><point><x>42</x><y>1.75</y></point></position><orientation><exact>3.1416</exact></orientation><time><exact>3</exact></time><velocity><exact>10</exact></velocity></state>
    </trajectory>
  </dynamicObstacle>
  <planningProblem id="100">
    <initialState>
      <position><point><x>5</x><y>-1.75</y></point></position>
      <velocity><exact>8</exact></velocity>
      <orientation><exact>0</exact></orientation>
      <yawRate><exact>0</exact></yawRate>
      <slipAngle><exact>0</exact></slipAngle>
      <time><exact>0</exact></time>
    </initialState>
    <goalState>
      <time><intervalStart>0</intervalStart><intervalEnd>50</intervalEnd></time>
      <position><lanelet ref="1"/></position>
    </goalState>
  </planningProblem>
</commonRoad>
