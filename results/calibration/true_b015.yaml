# the exact reality but the execution world's noise slope b = 0.15 (the planner assumes medium, 0.075)
name: true_b015
b: 0.15
