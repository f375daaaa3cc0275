# The tuning campaign behind fuzzy/insertion_tuned.yaml (arbench campaign tuning).
# Training geometries: the compressor's two rotors (paper 4, Table II) and seven more inside the rule base's
# universes; held-out geometries: four the fit never sees. Each training geometry is swept over the insertion
# force and the dither amplitude, each cell once under its own perturbation draw.
name: insertion-tuning
seed: 2018
trials: 1
perturbation: {mu_scale: 0.3}   # friction ±30 %
hand_error_mm: 0.5               # the peg's lateral error in the hand, ± per axis
hand_error_deg: 0.5              # its tilt in the hand, ± about x and y
peak_force_limit_n: 45.0   # the axial load the parallel gripper transmits without slip: 2 x 0.25 x 90 N grip
timeout_s: 20.0
forces: [-10.0, -20.0, -30.0, -40.0, -50.0]
dithers: [0.0, 0.75, 1.5]
evaluation_trials: 4
geometries:
  - {name: small_rotor, length_mm: 192, diameter_mm: 61, clearance_mm: 0.10}
  - {name: big_rotor, length_mm: 192, diameter_mm: 75.5, clearance_mm: 0.08}
  - {name: pin_short_tight, length_mm: 40, diameter_mm: 12, clearance_mm: 0.03}
  - {name: pin_long_loose, length_mm: 120, diameter_mm: 20, clearance_mm: 0.25}
  - {name: shaft_medium, length_mm: 100, diameter_mm: 40, clearance_mm: 0.05}
  - {name: shaft_long_tight, length_mm: 260, diameter_mm: 50, clearance_mm: 0.04}
  - {name: bush_wide_short, length_mm: 60, diameter_mm: 110, clearance_mm: 0.15}
  - {name: bush_wide_long, length_mm: 220, diameter_mm: 130, clearance_mm: 0.30}
  - {name: rod_thin_medium, length_mm: 150, diameter_mm: 8, clearance_mm: 0.12}
holdout:
  - {name: holdout_a, length_mm: 80, diameter_mm: 30, clearance_mm: 0.06}
  - {name: holdout_b, length_mm: 170, diameter_mm: 90, clearance_mm: 0.10}
  - {name: holdout_c, length_mm: 240, diameter_mm: 25, clearance_mm: 0.20}
  - {name: holdout_d, length_mm: 50, diameter_mm: 65, clearance_mm: 0.04}
