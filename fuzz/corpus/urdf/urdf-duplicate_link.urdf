<robot name="bad">
  <link name="base"/>
  <link name="base"/>
</robot>
