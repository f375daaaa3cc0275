# The compressor work cell: a KUKA LBR iiwa 14 R820 with a parallel gripper, and a screwdriver
# in the tool stand for screw tasks (the compressor needs none; the peg_board's M8 screw does).
# Poses are {xyz (m), wxyz}, each relative to a named frame. The assembly frame (the fixture)
# sits in front of the robot; parts are offered upright on feeders beside it, on a shelf 0.25 m up
# (the layout whose reach and joint ranges the executor's runs are tuned to).
schema_version: "1.1"
name: compressor_cell
gravity: [0.0, 0.0, -9.80665]  # m/s^2 in the world frame: "up" is +z
assembly_pose: {relative_to: world, xyz: [0.45, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
robot:
  model: kuka_lbr_iiwa_14_r820
  base: {relative_to: world, xyz: [0.0, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  base_frame: robot_base
  flange_frame: robot_flange
tools:
  - name: parallel_gripper
    kind: gripper
    tcp_frame: gripper_tcp
    stand_frame: stand_parallel_gripper
    task_types: [insert, place]
    max_opening: 0.11
    grasp_force: 60.0
  - name: screwdriver
    kind: screwdriver
    tcp_frame: screwdriver_tcp
    stand_frame: stand_screwdriver
    task_types: [screw]
    max_opening: 0.02
    grasp_force: 30.0
initial_tool: parallel_gripper
frames:
  - name: tool_stand
    pose: {relative_to: world, xyz: [-0.35, 0.45, 0.2], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - name: stand_parallel_gripper
    pose: {relative_to: tool_stand, xyz: [0.0, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - name: stand_screwdriver
    pose: {relative_to: tool_stand, xyz: [0.15, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - name: peg_tray
    pose: {relative_to: world, xyz: [0.30, -0.45, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
presentations:
  - part: small_rotor
    frame: feeder_small_rotor
    pose: {relative_to: world, xyz: [0.39, -0.26, 0.25], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - part: big_rotor
    frame: feeder_big_rotor
    pose: {relative_to: world, xyz: [0.52, -0.26, 0.25], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - part: lid
    frame: feeder_lid
    pose: {relative_to: world, xyz: [0.45, 0.30, 0.25], wxyz: [1.0, 0.0, 0.0, 0.0]}
  # the peg_board sample's parts, on a tray to the robot's right
  - part: peg_6
    frame: tray_peg_6
    pose: {relative_to: peg_tray, xyz: [0.0, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - part: peg_10
    frame: tray_peg_10
    pose: {relative_to: peg_tray, xyz: [0.04, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - part: peg_16
    frame: tray_peg_16
    pose: {relative_to: peg_tray, xyz: [0.08, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - part: peg_20
    frame: tray_peg_20
    pose: {relative_to: peg_tray, xyz: [0.12, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - part: screw_m8
    frame: tray_screw_m8
    pose: {relative_to: peg_tray, xyz: [0.16, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
fallback_presentation:
  part: any
  frame: presentation_area
  pose: {relative_to: world, xyz: [0.30, 0.65, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
