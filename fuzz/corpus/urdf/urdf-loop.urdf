<robot name="bad">
  <link name="a"/>
  <link name="b"/>
  <joint name="a_b" type="continuous"><parent link="a"/><child link="b"/></joint>
  <joint name="b_a" type="continuous"><parent link="b"/><child link="a"/></joint>
</robot>
