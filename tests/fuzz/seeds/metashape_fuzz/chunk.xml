<?xml version="1.0" encoding="UTF-8"?>
<document version="1.5.0">
  <chunk label="Drone" enabled="true">
    <sensors next_id="1">
      <sensor id="0" label="FC6310 (8.8mm)" type="frame">
        <resolution width="800" height="600"/>
        <calibration type="frame" class="adjusted">
          <resolution width="800" height="600"/>
          <f>1000</f><cx>2</cx><cy>-1</cy><b1>0.1</b1><b2>0</b2>
          <k1>-0.05</k1><k2>0.01</k2><k3>0</k3><k4>0</k4><p1>0.001</p1><p2>0</p2>
        </calibration>
      </sensor>
    </sensors>
    <components next_id="1" active_id="0">
      <component id="0" label="Component 1">
        <transform><rotation locked="false">1 0 0 0 1 0 0 0 1</rotation><translation locked="false">0 0 0</translation><scale locked="false">1</scale></transform>
      </component>
    </components>
    <cameras next_id="2" next_group_id="0">
      <camera id="0" sensor_id="0" component_id="0" label="DJI_0000"><transform>1 0 0 0 0 -1 0 0 0 0 -1 100 0 0 0 1</transform></camera>
      <camera id="1" sensor_id="0" component_id="0" label="DJI_0099"/>
    </cameras>
    <transform><rotation locked="false">1 0 0 0 1 0 0 0 1</rotation><translation locked="false">500 600 0</translation><scale locked="false">2</scale></transform>
  </chunk>
</document>
