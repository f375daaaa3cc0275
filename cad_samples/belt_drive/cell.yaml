# The belt_drive work cell: the compressor cell's iiwa 14 R820, gripper and screwdriver, laid out for this
# sample. Most of its tasks go in sideways (along the assembly's ±y), so the fixture stands 0.10 m up in front
# of the robot, and every part is offered on a feeder 0.25 m up with its grasp approach pointing down (the
# gripper takes it from above and turns it on the way): parts that move +y on feeders in front (-y), tipped
# -90 deg about x; parts that move -y behind (+y), tipped +90 deg; the two panels, placed from above, upright.
# `arbench plan cad_samples/belt_drive/package` picks this file up (a cell.yaml beside a package folder).
schema_version: "1.1"
name: belt_drive_cell
gravity: [0.0, 0.0, -9.80665]
assembly_pose: {relative_to: world, xyz: [0.50, 0.0, 0.10], wxyz: [1.0, 0.0, 0.0, 0.0]}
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
  # in front beside the fixture (from behind the robot the arm reached the nut feeder at four joint limits), turned
  # 180 deg about z: unturned, the move to it from the drive pulley flipped the wrist (q6 through 0, q5 to 2.9) and
  # the nut's first turn-in stroke then ran joint 7 into its limit (not_engaged); turned, every joint stays mid-range
  - name: tool_stand
    pose: {relative_to: world, xyz: [0.20, 0.50, 0.2], wxyz: [0.0, 0.0, 0.0, 1.0]}
  - name: stand_parallel_gripper
    pose: {relative_to: tool_stand, xyz: [0.0, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - name: stand_screwdriver  # 0.15 m along the turned stand's x: at (0.05, 0.50, 0.2) in the world
    pose: {relative_to: tool_stand, xyz: [0.15, 0.0, 0.0], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - name: front_feeders
    pose: {relative_to: world, xyz: [0.30, -0.28, 0.25], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - name: back_feeders
    pose: {relative_to: world, xyz: [0.35, 0.30, 0.25], wxyz: [1.0, 0.0, 0.0, 0.0]}
presentations:
  # each panel stands 0.2 m beside its place on the plate, so that it comes in straight across: from beside the
  # feeders (x 0.30) the upright panel's transfer ran into the motor pulley and the motor on them (collision)
  - part: panel_left
    frame: feeder_panel_left
    pose: {relative_to: world, xyz: [0.40, -0.20, 0.10], wxyz: [1.0, 0.0, 0.0, 0.0]}
  - part: panel_right
    frame: feeder_panel_right
    pose: {relative_to: world, xyz: [0.60, 0.20, 0.10], wxyz: [1.0, 0.0, 0.0, 0.0]}
  # in front: they move +y. A part held meets the analytic bore of a part it mates with still on its feeder (the
  # model's hole block is a ring 40 mm wider than the bore): the idler pulley is 0.14 m from its spacer (at 0.05 m
  # the spacer's transfer met the pulley's block, 101 N: collision). The idler stack's parts are beyond the left
  # panel's presentation (x 0.31..0.49 at y -0.2, where it still stands in the idler-stack test, which leaves the
  # panel out: from x 0.41 the spacer ran into it, 144 N). The motor pulley is 0.10 m before the bearing, so its
  # transfer clears it (0.06 m apart it clipped it, 85 N); at the row's far end (x 0.71) its insertion on the
  # motor's shaft ended tilted 0.105 deg (rigid hand or compliant grasp alike, no slip), from here 0.033 deg
  - part: motor_pulley
    frame: feeder_motor_pulley
    pose: {relative_to: front_feeders, xyz: [-0.04, 0.0, 0.0], wxyz: [0.70710678, -0.70710678, 0.0, 0.0]}
  - part: bearing
    frame: feeder_bearing
    pose: {relative_to: front_feeders, xyz: [0.06, 0.0, 0.0], wxyz: [0.70710678, -0.70710678, 0.0, 0.0]}
  - part: shaft_spacer
    frame: feeder_shaft_spacer
    pose: {relative_to: front_feeders, xyz: [0.11, 0.0, 0.0], wxyz: [0.70710678, -0.70710678, 0.0, 0.0]}
  - part: drive_pulley
    frame: feeder_drive_pulley
    pose: {relative_to: front_feeders, xyz: [0.17, 0.0, 0.0], wxyz: [0.70710678, -0.70710678, 0.0, 0.0]}
  - part: idler_spacer
    frame: feeder_idler_spacer
    pose: {relative_to: front_feeders, xyz: [0.23, 0.0, 0.0], wxyz: [0.70710678, -0.70710678, 0.0, 0.0]}
  - part: washer
    frame: feeder_washer
    pose: {relative_to: front_feeders, xyz: [0.28, 0.0, 0.0], wxyz: [0.70710678, -0.70710678, 0.0, 0.0]}
  - part: nut
    frame: feeder_nut
    pose: {relative_to: front_feeders, xyz: [0.31, 0.0, 0.0], wxyz: [0.70710678, -0.70710678, 0.0, 0.0]}
  - part: idler_pulley
    frame: feeder_idler_pulley
    pose: {relative_to: front_feeders, xyz: [0.37, 0.0, 0.0], wxyz: [0.70710678, -0.70710678, 0.0, 0.0]}
  # behind: they move -y
  - part: motor
    frame: feeder_motor
    pose: {relative_to: back_feeders, xyz: [0.0, 0.0, 0.0], wxyz: [0.70710678, 0.70710678, 0.0, 0.0]}
  - part: shaft
    frame: feeder_shaft
    pose: {relative_to: back_feeders, xyz: [0.12, 0.0, 0.0], wxyz: [0.70710678, 0.70710678, 0.0, 0.0]}
  - part: end_cap
    frame: feeder_end_cap
    pose: {relative_to: back_feeders, xyz: [0.20, 0.0, 0.0], wxyz: [0.70710678, 0.70710678, 0.0, 0.0]}
  - part: idler_pin
    frame: feeder_idler_pin
    pose: {relative_to: back_feeders, xyz: [0.28, 0.0, 0.0], wxyz: [0.70710678, 0.70710678, 0.0, 0.0]}
