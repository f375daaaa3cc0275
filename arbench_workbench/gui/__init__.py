"""The FreeCAD GUI layer of the ARBench workbench: commands, view providers and task panels over `core`."""
