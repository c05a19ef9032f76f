"""The robot side: kinematics, odometry, path frames, controller, speed ramp, command
buffer and executive, sonar, and the simulated plant with its error model.

Internal units are mm, radians and seconds. This package imports nothing of the others.
"""
