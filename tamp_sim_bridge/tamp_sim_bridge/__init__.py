"""Stochastic MuJoCo execution world behind simulated OptiTrack and UR5 topics."""
