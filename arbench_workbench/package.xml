<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>ARBench</name>
  <description>Annotate CAD assemblies for robotic assembly: feature, grasp and task frames on parts; Insert, Place and Screw tasks with their geometric parameters; symmetry; export of an assembly package (assembly.json and STL meshes) for the arbench planner.</description>
  <version>0.1.0</version>
  <date>2026-12-12</date>
  <maintainer email="arbench@example.org">arbench developers</maintainer>
  <license>MIT</license>
  <icon>resources/icons/ARBench.svg</icon>
  <freecadmin>0.20.0</freecadmin>
  <pythonmin>3.8</pythonmin>
  <tag>assembly</tag>
  <tag>robotics</tag>
  <tag>annotation</tag>
  <content>
    <workbench>
      <name>ARBench</name>
      <classname>ARBenchWorkbench</classname>
      <subdirectory>./</subdirectory>
      <icon>resources/icons/ARBench.svg</icon>
    </workbench>
  </content>
</package>
