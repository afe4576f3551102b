<robot name="bad">
  <link name="base"/>
  <link name="arm"/>
  <link name="stray"/>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="arm"/></joint>
</robot>
