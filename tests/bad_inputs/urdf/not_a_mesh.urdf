<robot name="bad">
  <link name="base">
    <visual><geometry><mesh filename="../meshes/not_a_mesh.dae"/></geometry></visual>
  </link>
</robot>
