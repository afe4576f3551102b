<robot name="bad">
  <link name="base"/>
  <link name="arm"/>
  <joint name="wrist" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 0"/></joint>
</robot>
