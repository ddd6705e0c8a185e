<?xml version="1.0"?>
<!-- The folder is shipped_description; this file names the package as its repository does. -->
<package format="2">
  <name>shipped_robot</name>
  <version>1.0.0</version>
  <description>Test arm for pvsim import-urdf</description>
  <maintainer email="pvsim@example.org">pvsim</maintainer>
  <license>BSD</license>
</package>
