"""UMBmark (Borenstein and Feng 1996): the bidirectional square test of a robot's odometry,
the systematic errors it derives (E_d, E_b), the corrected odometry constants, and the
before-and-after report of ``workbench calibrate umbmark`` (docs/calibration.md)."""
