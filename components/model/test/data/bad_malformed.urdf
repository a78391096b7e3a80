<?xml version="1.0"?>
<!-- Bad input fixture: not well-formed XML -->
<robot name="bad">
  <link name="base"
</robot>
