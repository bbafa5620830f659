# A cell the planner was not designed on: worn surfaces (friction 10-50% below the model,
# never above), heavier objects than the scene says (mass x1.1-1.5), a larger true noise
# slope than the planner's medium (b = 0.1 against 0.075), and lab-like sensing.
name: worn
friction_scale: [0.5, 0.9]
mass_scale: [1.1, 1.5]
table_friction_scale: [0.5, 0.9]
size_error_m: 0.003
com_offset_m: 0.01
b: 0.1
mocap_noise_m: 0.002
mocap_noise_rad: 0.01
mocap_latency_s: 0.02
command_latency_s: 0.04
