<robot name="bad">
  <link name="base">
    <visual><geometry><mesh filename="package://no_such_package/meshes/base.stl"/></geometry></visual>
  </link>
</robot>
