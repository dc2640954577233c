<?xml version="1.0" encoding="UTF-8"?>
<!-- Obstacle shapes that are not centred on their state (CommonRoad: a
     shape primitive's centre and orientation are relative to the obstacle's
     position and orientation). Three obstacles, each with a non-zero state
     orientation:
       10  parked vehicle, static: rectangle 4.4 x 1.9 with centre (1.2, -0.4)
           and orientation 0.3, at (20, -1.75), orientation 0.25;
       11  pedestrian, dynamic (steps 0..3): circle of radius 0.35 with centre
           (0.5, 0.2); at step 2 at (29.8, 2.2), orientation 2.2;
       12  car, dynamic (steps 0..2): polygon (1, 0) (3, 0.5) (2.5, 2)
           (0.5, 1.5), its bounding box centred on (1.75, 1) in the
           obstacle's frame; at step 2 at (40.6, 0.95), orientation -0.65.
     Read by tests/test_obstacle_box.cpp and tests/python/test_shape_offsets.py. -->
<commonRoad timeStepSize="0.1" commonRoadVersion="2020a" author="umbra" affiliation="umbra tests" source="hand-written" benchmarkID="ZAM_ShapeOffsets-1_1_T-1" date="2025-01-01">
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
      <point><x>60</x><y>0</y></point>
    </leftBound>
    <rightBound>
      <point><x>0</x><y>-3.5</y></point>
      <point><x>60</x><y>-3.5</y></point>
    </rightBound>
    <adjacentLeft ref="2" drivingDir="opposite"/>
    <laneletType>urban</laneletType>
  </lanelet>
  <lanelet id="2">
    <leftBound>
      <point><x>60</x><y>0</y></point>
      <point><x>0</x><y>0</y></point>
    </leftBound>
    <rightBound>
      <point><x>60</x><y>3.5</y></point>
      <point><x>0</x><y>3.5</y></point>
    </rightBound>
    <adjacentLeft ref="1" drivingDir="opposite"/>
    <laneletType>urban</laneletType>
  </lanelet>
  <staticObstacle id="10">
    <type>parkedVehicle</type>
    <shape>
      <rectangle><length>4.4</length><width>1.9</width><orientation>0.3</orientation><center><x>1.2</x><y>-0.4</y></center></rectangle>
    </shape>
    <initialState>
      <position><point><x>20</x><y>-1.75</y></point></position>
      <orientation><exact>0.25</exact></orientation>
      <time><exact>0</exact></time>
    </initialState>
  </staticObstacle>
  <dynamicObstacle id="11">
    <type>pedestrian</type>
    <shape>
      <circle><radius>0.35</radius><center><x>0.5</x><y>0.2</y></center></circle>
    </shape>
    <initialState>
      <position><point><x>30</x><y>2</y></point></position>
      <orientation><exact>2</exact></orientation>
      <time><exact>0</exact></time>
      <velocity><exact>1.2</exact></velocity>
    </initialState>
    <trajectory>
      <state><position><point><x>29.9</x><y>2.1</y></point></position><orientation><exact>2.1</exact></orientation><time><exact>1</exact></time><velocity><exact>1.2</exact></velocity></state>
      <state><position><point><x>29.8</x><y>2.2</y></point></position><orientation><exact>2.2</exact></orientation><time><exact>2</exact></time><velocity><exact>1.3</exact></velocity></state>
      <state><position><point><x>29.7</x><y>2.3</y></point></position><orientation><exact>2.3</exact></orientation><time><exact>3</exact></time><velocity><exact>1.3</exact></velocity></state>
    </trajectory>
  </dynamicObstacle>
  <dynamicObstacle id="12">
    <type>car</type>
    <shape>
      <polygon>
        <point><x>1</x><y>0</y></point>
        <point><x>3</x><y>0.5</y></point>
        <point><x>2.5</x><y>2</y></point>
        <point><x>0.5</x><y>1.5</y></point>
        <point><x>1</x><y>0</y></point>
      </polygon>
    </shape>
    <initialState>
      <position><point><x>40</x><y>1</y></point></position>
      <orientation><exact>-0.6</exact></orientation>
      <time><exact>0</exact></time>
      <velocity><exact>3</exact></velocity>
    </initialState>
    <trajectory>
      <state><position><point><x>40.3</x><y>1</y></point></position><orientation><exact>-0.6</exact></orientation><time><exact>1</exact></time><velocity><exact>3</exact></velocity></state>
      <state><position><point><x>40.6</x><y>0.95</y></point></position><orientation><exact>-0.65</exact></orientation><time><exact>2</exact></time><velocity><exact>2.5</exact></velocity></state>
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
