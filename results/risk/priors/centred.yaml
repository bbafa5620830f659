# A prior that knows only the size of the model's errors, not their sign: friction and mass
# within a third of the model's either way (the `lab` reality's model fields).
name: centred-prior
friction_scale: [0.67, 1.33]
mass_scale: [0.67, 1.33]
table_friction_scale: [0.67, 1.33]
size_error_m: 0.003
com_offset_m: 0.01
