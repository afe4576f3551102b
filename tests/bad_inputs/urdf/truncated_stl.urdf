<robot name="bad">
  <link name="base">
    <collision><geometry><mesh filename="../meshes/truncated.stl"/></geometry></collision>
  </link>
</robot>
