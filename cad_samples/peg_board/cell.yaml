# The peg_board's work cell: the compressor cell's iiwa 14, gripper and screwdriver, laid out for this
# sample as an integrator would. The plate is clamped on a 0.2 m riser in front of the robot (on the
# table at z = 0 its holes are at the iiwa's elbow limit), the pegs and the screw stand upright in a
# tray on a shelf beside it at the same height. `arbench plan|execute|demo` use this file for the
# peg_board because it sits beside the sample's package (see docs/README-execution.md).
schema_version: "1.1"
name: peg_board_cell
gravity: [0.0, 0.0, -9.80665]
assembly_pose: {relative_to: world, xyz: [0.52, 0.0, 0.2], wxyz: [1.0, 0.0, 0.0, 0.0]}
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
    pose: {relative_to: world, xyz: [0.2, 0.45, 0.2], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - name: stand_parallel_gripper
    pose: {relative_to: tool_stand, xyz: [0.0, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - name: stand_screwdriver
    pose: {relative_to: tool_stand, xyz: [0.15, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - name: peg_tray
    pose: {relative_to: world, xyz: [0.38, -0.26, 0.2], wxyz: [1.0, 0.0, 0.0, 0.0]}
presentations:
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
