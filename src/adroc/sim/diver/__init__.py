"""The simulated diver: a 3-D body of keypoints, its postures and its scripted motion."""
