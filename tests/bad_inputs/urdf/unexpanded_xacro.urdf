<?xml version="1.0"?>
<!-- An expanded file keeps xmlns:xacro, and comments may say ${anything}: this one is not expanded. -->
<robot name="bad" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="$(find my_robot)/urdf/arm.xacro"/>
  <link name="base"/>
</robot>
