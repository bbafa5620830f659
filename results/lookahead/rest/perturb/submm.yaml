# The planner's model exactly, but motion capture reads each object's x and y with 0.3 mm
# of noise (std): a perturbation below what any real tracker resolves, which carries no
# information. `results/lookahead/rest/perturb.sh` runs push-changing under it.
name: submm
mocap_noise_m: 0.0003
