"""The simulated vehicle: profile, 6-DOF dynamics, thrusters and the actuation chain."""
