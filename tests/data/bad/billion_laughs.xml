<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE commonRoad [
  <!ENTITY lol "lol">
  <!ENTITY lol1 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
  <!ENTITY lol2 "&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;">
  <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
  <!ENTITY lol4 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
  <!ENTITY lol5 "&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;&lol4;">
  <!ENTITY lol6 "&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;&lol5;">
  <!ENTITY lol7 "&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;&lol6;">
  <!ENTITY lol8 "&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;&lol7;">
  <!ENTITY lol9 "&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;&lol8;">
]>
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
      <point><x>&lol9;</x><y>0</y></point>
      <point><x>50</x><y>0</y></point>
    </leftBound>
    <rightBound>
      <point><x>0</x><y>-3.5</y></point>
      <point><x>50</x><y>-3.5</y></point>
    </rightBound>
    <laneletType>urban</laneletType>
  </lanelet>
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
