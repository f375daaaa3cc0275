# Tuned from simulated trials by `arbench campaign tuning` (assembly_service/campaigns/tuning.py).
# Campaign spec: assembly_service/campaigns/specs/tuning.yaml (name 'insertion-tuning', seed 2018).
# Trials: 167 (9 training geometries x 5 forces x 3 dithers x 1, plus 4 held-out geometries x 2 bases x 4).
# Only the output sets were fitted (fuzzy.tuning.fit on the best cell per geometry); inputs and rules are the hand base's.
# Fit RMS before -> after: insertion_force 9.41 -> 0.655, dither_amplitude 1.03 -> 0.601
# The planner keeps the hand base (fuzzy/insertion.yaml) unless the cell configuration names this one.
schema_version: 1
name: insertion_tuned
description: "The insertion rule base with its output sets fitted to simulated trials (insertion-tuning, seed 2018); see the header."
and_method: min
or_method: max
implication: min
aggregation: max
defuzzification: centroid
resolution: 101
inputs:
  - name: length
    unit: "mm"
    universe: [0, 400]
    description: "Insertion length of the peg (its engagement with the hole)."
    sets:
      - {name: very_short, mf: gaussmf, params: [42.5, 0]}
      - {name: short, mf: gaussmf, params: [42.5, 100]}
      - {name: medium, mf: gaussmf, params: [42.5, 200]}
      - {name: long, mf: gaussmf, params: [42.5, 300]}
      - {name: very_long, mf: gaussmf, params: [42.5, 400]}
  - name: diameter
    unit: "mm"
    universe: [0, 150]
    description: "Peg diameter."
    sets:
      - {name: very_small, mf: gaussmf, params: [15.9, -3.35]}
      - {name: small, mf: gaussmf, params: [15.5, 30.8]}
      - {name: medium, mf: gaussmf, params: [15.6, 65.8]}
      - {name: large, mf: gaussmf, params: [18.5, 101]}
      - {name: very_large, mf: gaussmf, params: [15.8, 139]}
  - name: clearance
    unit: "mm"
    universe: [0, 0.5]
    description: "Diametral clearance, hole diameter minus peg diameter."
    sets:
      - {name: very_small, mf: gaussmf, params: [0.0526, -0.0177]}
      - {name: small, mf: gaussmf, params: [0.071, 0.106]}
      - {name: medium, mf: gaussmf, params: [0.0803, 0.23]}
      - {name: large, mf: gaussmf, params: [0.0798, 0.358]}
      - {name: very_large, mf: gaussmf, params: [0.0929, 0.5]}
outputs:
  - name: insertion_force
    unit: "N"
    universe: [-60, 0]
    description: "Force setpoint along the task frame's z; negative pushes the peg in. Sets name its magnitude."
    sets:
      - {name: very_small, mf: gaussmf, params: [1.844, -27.36]}
      - {name: small, mf: gaussmf, params: [2.688, -32.89]}
      - {name: medium, mf: gaussmf, params: [8.039, -38.9]}
      - {name: large, mf: gaussmf, params: [8.061, -42.44]}
      - {name: very_large, mf: gaussmf, params: [0.4568, -53.89]}
  - name: dither_amplitude
    unit: "N*m"
    universe: [0, 2.5]
    description: "Amplitude of the dither torques about the task frame's x and y."
    sets:
      - {name: very_small, mf: gaussmf, params: [0.255, -0.5483]}
      - {name: small, mf: gaussmf, params: [0.04823, -0.3046]}
      - {name: medium, mf: gaussmf, params: [0.1612, -0.002098]}
      - {name: large, mf: gaussmf, params: [0.1805, 0.3671]}
      - {name: very_large, mf: gaussmf, params: [0.1151, 0.7237]}
rules:
  - rule: "if diameter is small then insertion force is large"
    source: "paper 4, Listing 1"
  - rule: "if clearance is medium then insertion force is medium"
    source: "paper 4, Listing 1"
  - rule: "if length is long then insertion force is small"
    source: "paper 4, Listing 1"
  - rule: "if clearance is very small then dither amplitude is very large"
    source: "paper 4, Listing 1"
  - rule: "if diameter is small and length is long then dither amplitude is medium"
    source: "paper 4, Listing 1"
  - rule: "if diameter is very_large then insertion_force is very_large"
    reason: "A larger diameter means more friction area: the widest pegs need the most push."
  - rule: "if diameter is large then insertion_force is large"
    reason: "A larger diameter means more friction area along the bore wall."
  - rule: "if diameter is medium then insertion_force is medium"
    reason: "A mid-size peg has a mid-size friction area."
  - rule: "if diameter is very_small then insertion_force is small"
    reason: "A thin peg has little friction area; a light push avoids bending it."
  - rule: "if clearance is very_small then insertion_force is large"
    reason: "A tight fit presses the peg against the wall more often, so friction is higher."
  - rule: "if clearance is very_large then insertion_force is very_small"
    reason: "A loose fit hardly touches the wall: little friction to overcome."
  - rule: "if length is very_long and clearance is not very_large then insertion_force is very_large"
    reason: "A longer peg means more wall contact; unless the fit is loose it rubs over the whole length."
  - rule: "if length is very_short then insertion_force is very_small"
    reason: "A short insertion has little wall contact and ends before friction builds up."
  - rule: "if clearance is small then dither_amplitude is large"
    reason: "Smaller clearance needs more dither to free two-point contacts and avoid wedging."
  - rule: "if clearance is medium then dither_amplitude is medium"
    reason: "Smaller clearance needs more dither; a medium clearance needs a medium amount."
  - rule: "if clearance is large then dither_amplitude is small"
    reason: "A large clearance leaves room to self-align, so little dither is needed."
  - rule: "if clearance is very_large then dither_amplitude is very_small"
    reason: "A very loose fit cannot wedge (the wedging tilt c/mu is large): almost no dither."
  - rule: "if diameter is very_large and clearance is small then dither_amplitude is very_large"
    weight: 0.8
    reason: "A larger diameter means more friction area and a longer lever for jamming moments: one set more dither."
  - rule: "if diameter is very_small and clearance is small then dither_amplitude is medium"
    reason: "A thin peg develops small friction moments, and a large dither torque would bend it: one set less."
  - rule: "if length is very_long and clearance is medium then dither_amplitude is large"
    reason: "A longer peg means more wall contact and more chances of two-point contact: one set more dither."
  - rule: "if length is very_short and clearance is medium then dither_amplitude is small"
    weight: 0.5
    reason: "A very short insertion is over before a jam can develop: one set less dither."
