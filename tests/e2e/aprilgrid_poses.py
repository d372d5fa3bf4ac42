"""aprilgrid_poses.py: camera poses T_world_cam (16 numbers a line) looking at the centre of the
aprilgrid:6x6:0.088:0.3 target of `generate target --board` from its front (+z), 1.0-1.25 m away,
tilted up to 20 deg about x and y and rolled: the views of the AprilGrid calibration test."""
import math, sys
# Camera poses T_world_cam looking at the grid's centre from its front (+z), tilted about x and y.
cx, cy = 0.35, 0.35
def mat(a, b, c):
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    Ry = [[ca, 0, sa], [0, 1, 0], [-sa, 0, ca]]
    Rx = [[1, 0, 0], [0, cb, -sb], [0, sb, cb]]
    Rz = [[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]]
    F = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
    mul = lambda A, B: [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return mul(mul(mul(Ry, Rx), F), Rz)
for a, b, c, d in [(0, 0, 0, 1.25), (0.35, 0, 0.1, 1.15), (-0.35, 0, -0.1, 1.15), (0, 0.35, 0, 1.15), (0, -0.35, 0.2, 1.15),
                   (0.3, 0.3, 0, 1.05), (-0.3, -0.3, 0.15, 1.05), (0.3, -0.3, -0.2, 1.05), (-0.3, 0.3, 0, 1.0)]:
    R = mat(a, b, c)
    p = [cx - d * R[0][2], cy - d * R[1][2], 0 - d * R[2][2]]
    print(" ".join(f"{R[i][0]:.12f} {R[i][1]:.12f} {R[i][2]:.12f} {p[i]:.9f}" for i in range(3)) + " 0 0 0 1")
