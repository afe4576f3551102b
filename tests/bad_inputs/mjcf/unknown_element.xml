<mujoco model="odd">
  <worldbody>
    <teapot size="1"/>
  </worldbody>
</mujoco>
