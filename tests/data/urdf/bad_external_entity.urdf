<?xml version="1.0"?>
<!-- an external entity: a parser that resolves it would read a local file into the robot's name -->
<!DOCTYPE robot [
  <!ENTITY secret SYSTEM "file:///etc/passwd">
]>
<robot name="&secret;">
  <link name="base"/>
</robot>
