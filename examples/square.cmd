' Figure 9's square, unrolled to plain commands (cm, degrees), for robot 1.
GO 100 0 0 -20
GOREL 0 100 90 -20
GOREL 0 100 90 -20
GOREL 0 100 90 -20
STOP 0 0 -90
