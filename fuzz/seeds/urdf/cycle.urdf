<robot name="cycle">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>
  <joint name="bc" type="floating"><parent link="b"/><child link="c"/></joint>
  <joint name="ca" type="planar"><parent link="c"/><child link="a"/></joint>
</robot>
