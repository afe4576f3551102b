<robot name="bad">
  <link name="base">
    <visual><geometry><mesh filename="meshes/does_not_exist.stl"/></geometry></visual>
  </link>
</robot>
