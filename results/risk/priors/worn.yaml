# A lab's prior for a cell with worn surfaces (results/risk/worn.yaml): friction at or below
# the model's (to half of it), objects as heavy as the scene says or up to half heavier.
# Only the planner's model: no b, no sensing (tamp_planner.prior).
name: worn-prior
friction_scale: [0.5, 1.0]
mass_scale: [1.0, 1.5]
table_friction_scale: [0.5, 1.0]
